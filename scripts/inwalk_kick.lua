-- The in-walk kick, the paper's proposed model (section 4.2, Table 1; Table 2's parameters): rho,
-- gamma and phi seen from the robot's centre, phaseType, one decision per gait half-step, three
-- agents (vx, vy, vtheta) learning in parallel with the same reward (equation 5). The
-- declarations are inwalk_kick_common.lua's M.proposed, shared with inwalk_kick_sharp.lua.
local kick = import "inwalk_kick_common"

kick.proposed { name = "inwalk_kick" }

-- A variant scenario can import this one and change its reward's parameters (inwalk_kick_k500.lua).
return kick
