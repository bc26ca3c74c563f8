-- The default in-walk kick before its step size went to 0.3 (inwalk_kick_sharp.lua with alpha =
-- 0.1, Table 2's) exploring per episode as the paper's Table 2 does: epsilon = exp(-60 episode /
-- 6000), Table 2's exp(-15 episode / 1500), instead of its decay of 15 stretched over the 6,000
-- episodes. Over 30 trials its mean errors reach the K = 50 reproduction's final ones at episode
-- 541 instead of 841 (alpha 0.1 exploring longer) and its held-out goal rate is 64 % median (10th
-- percentile 47 %) instead of 67 % (54 %): docs/results.md, "Speed of learning".
local kick = import "inwalk_kick_common"
kick.K = 500
kick.psi0 = 100
kick.alpha0 = 7

kick.proposed { name = "inwalk_kick_sharp_quick", episodes = 6000, decay = 60, alpha = 0.1 }

return kick
