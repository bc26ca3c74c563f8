-- Ball-dribbling (dribble_common.lua) as dribble.lua, with a scripted dribbler that sees only
-- what the 13 x 9 x 9 table sees: the state's nearest node (`evaluate --oracle`). A policy of
-- the table can do what it does, so its figures bound how well the table could learn to
-- dribble here from below (docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_table_oracle",
  summary = "dribble.lua; its scripted dribbler acts on the table's nearest node of the state",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  oracle = "nodes",
}

return dribble
