-- The default in-walk kick for users, the main job and the shipped model: the paper's proposed
-- model (inwalk_kick_common.lua's M.proposed, as inwalk_kick.lua) with equation 5's touch reward
-- sharpened and longer training (6,000 episodes).
-- K = 500 instead of 50 (inwalk_kick_k500.lua: a detour around the ball to aim then pays for good
-- kicks, not only near-perfect ones), psi0 = 100 mm instead of 300 and alpha0 = 7 deg instead of
-- 14: a goal needs the ball to roll 1.5 m and the best straight kick rolls 1.57 m, so only a
-- near-perfect kick scores; with psi0 = 300 mm a kick 10 cm short still earns 72 % of the best
-- kick's reward, with 100 mm 37 %. The sharper reward needs more episodes than Table 2's 1,500.
-- The measurements behind these choices: docs/results.md. The paper's reproductions keep K = 50,
-- psi0 = 300 mm, alpha0 = 14 deg and 1,500 episodes.
local kick = import "inwalk_kick_common"
kick.K = 500
kick.psi0 = 100
kick.alpha0 = 7

kick.proposed { name = "inwalk_kick_sharp", episodes = 6000 }

return kick
