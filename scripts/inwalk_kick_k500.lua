-- The previous default: the paper's proposed model (inwalk_kick_common.lua's M.proposed, as
-- inwalk_kick.lua) with a touch reward ten times the paper's, K = 500 instead of 50. Equation 5's
-- approach reward costs up to 3 per decision, so with K = 50 a detour around the ball to aim pays
-- only for near-perfect kicks; with K = 500 it pays for good ones, and training halves the errors
-- (docs/results.md). The paper's reproductions keep K = 50.
local kick = import "inwalk_kick_common"
kick.K = 500

kick.proposed { name = "inwalk_kick_k500" }

return kick
