-- The default in-walk kick for users, the main job and the shipped model: the paper's proposed
-- model (inwalk_kick_common.lua's M.proposed, as inwalk_kick.lua) with equation 5's touch reward
-- sharpened, a larger step size and longer training (6,000 episodes).
-- K = 500 instead of 50 (inwalk_kick_k500.lua: a detour around the ball to aim then pays for good
-- kicks, not only near-perfect ones), psi0 = 100 mm instead of 300 and alpha0 = 7 deg instead of
-- 14: a goal needs the ball to roll 1.5 m and the best straight kick rolls 1.57 m, so only a
-- near-perfect kick scores; with psi0 = 300 mm a kick 10 cm short still earns 72 % of the best
-- kick's reward, with 100 mm 37 %. The sharper reward needs more episodes than Table 2's 1,500.
-- alpha = 0.3 instead of Table 2's 0.1: over 30 trials the held-out goal rate's median rose from
-- 67 % to 87 % (10th percentile 54 % to 80 %) and the errors fall quicker.
-- The triangular kernel over the same support (width 3 spacings), its features not normalised
-- (the Figure 5 factorial, 2026-12-24): the same step size then moves Q about five times as far
-- as over normalised 3-sigma Gaussians, near the best effective step; over 10 trials at 6,000
-- episodes the held-out goal rate rose from 87 % to 97 % (docs/results.md, "Figure 5 as a
-- factorial").
-- The measurements behind these choices: docs/results.md. The paper's reproductions keep K = 50,
-- psi0 = 300 mm, alpha0 = 14 deg, alpha = 0.1, 1,500 episodes and normalised 3-sigma Gaussians.
local kick = import "inwalk_kick_common"
kick.K = 500
kick.psi0 = 100
kick.alpha0 = 7

kick.proposed {
  name = "inwalk_kick_sharp", episodes = 6000, alpha = 0.3,
  basis = { kernel = "triangular", normalised = false },
}

return kick
