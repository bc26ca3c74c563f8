% fsrl's scripted dribbler in the authors' world (run_scripted.sh; scripted.patch): their
% RUN_SCRIPT with their DRL-CA settings, every action replaced by the rule of fsrl's
% dribble_common.lua on the state (nodes = 0) or on the table's nearest node of it (nodes = 1).
% The rule's parameters are swept, as fsrl's were in fsrl's world: near (mm: full speed while
% the ball is further ahead than this, else touch mm/s) and gain (of vy on the distance off the
% ball-to-target line and of vtheta on gamma + phi). Variables set by the caller: episodes,
% seed, out. Writes one row per setting: nodes near touch gain fitness speed faults goals.
warning("off", "all");
global opti; opti = 0;
global flagFirst; flagFirst = true;
global PEER_EPISODES; PEER_EPISODES = episodes;
global PEER_LOG; global PEER_RULE;
res = [];
for nodes = [0 1]
  for near = [30 60 100 150 200 300]
    for touch = [20 40 60 80 100]
      for gain = [1 2 4]
        PEER_LOG = [];
        PEER_RULE = struct("near", near, "touch", touch, "gain", gain, "nodes", nodes);
        rand("state", seed); randn("state", seed);
        evalc("RUN_SCRIPT([0.2 11 7 0.8 0.9 1 1.5], 1);");
        fitness = (100 - PEER_LOG(:, 1) + PEER_LOG(:, 2)) / 2;
        res(end + 1, :) = [nodes near touch gain mean(fitness) mean(PEER_LOG(:, 1:3))];
      end
    end
  end
end
dlmwrite(out, res, "precision", "%.4f");
