% One run of the authors' dribbling prototype (dleottau/Thesis-DRL, Dribbling/ at e52059d,
% patched by e52059d.patch) under Octave, for fsrl's side-by-side comparison (run.sh).
% Called with the variables approach ("ca" or "ind"), run (the seed), episodes and out (a CSV
% path) set: writes one row per episode: speed %, faults %, goal (0/1), seconds simulated,
% and the wall seconds of the whole run in a last row's first column.
warning("off", "all");  % their softmax_selection.m warns of a Matlab-style & on every call
global opti; opti = 0;
global flagFirst; flagFirst = true;
global PEER_EPISODES; PEER_EPISODES = episodes;
global PEER_LOG;
% RUN_SCRIPT's x: [alpha softmax decay lambda beta MAapproach k], their finalTests/ runs.
if strcmp(approach, "ca")
  x = [0.2 11 7 0.8 0.9 1 1.5];   % DRL_25Runs_Noise0.1_MA1_alpha0.2_lambda0.8_softmax11_decay7
else
  x = [0.5 70 6 0.9 0.9 0 1.5];   % DRL_25Runs_Noise0.1_MA0_alpha0.5_lambda0.9_softmax70_decay6
end
rand("state", run); randn("state", run);
t0 = tic;
RUN_SCRIPT(x, 1);
wall = toc(t0);
dlmwrite(out, [PEER_LOG; wall 0 0 0], "precision", "%.6f");
% With no_fa.patch: the frequency factor each step would have had, its mean per episode.
global FA_LOG FA_I;
if ~isempty(FA_I)
  [d, n, e] = fileparts(out);
  dlmwrite(fullfile(d, ["fap-" n e]), accumarray(FA_LOG(1:FA_I, 1), FA_LOG(1:FA_I, 2), [], @mean), "precision", "%.6f");
end
