-- The default in-walk kick for users and the shipped model's scenario: the paper's proposed
-- model (inwalk_kick.lua, everything declared there) with a touch reward ten times the paper's,
-- K = 500 instead of 50. Equation 5's approach reward costs up to 3 per decision, so with K = 50
-- a detour around the ball to aim pays only for near-perfect kicks; with K = 500 it pays for good
-- ones, and training halves the errors (docs/results.md). The paper's reproductions keep K = 50.
local kick = import "inwalk_kick"
kick.K = 500
