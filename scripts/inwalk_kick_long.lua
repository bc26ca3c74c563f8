-- The paper's proposed model with the paper's reward (inwalk_kick.lua: K = 50, psi0 = 300 mm,
-- alpha0 = 14 deg, Table 2's learning parameters) trained for 8,000 episodes instead of Table 2's
-- 1,500; epsilon = exp(-15 episode / episodes) stretches with them. One change, a schedule: with
-- 1,500 episodes the paper's reward reaches 0 to 24 % goals on held-out starts, with 8,000 a
-- median of 50 % over 15 trials (docs/results.md).
local kick = import "inwalk_kick_common"

kick.proposed { name = "inwalk_kick_long", episodes = 8000 }

return kick
