/* A robot's control loop in C: the deployer serves a model and swaps in the ones dropped into a
 * folder while a 100 Hz loop decides. Usage: fsrl_robot_loop_c MODEL.h5 MODELS_DIR [SECONDS]
 *
 * Before the loop, everything that allocates or may block: the deployer (it validates the model
 * and its plugin in a child process), the reader, mlockall so that no page of the loop faults.
 * In the loop: fsrl_deployer_decide (no allocation, no lock, no I/O); a model dropped into
 * MODELS_DIR is validated off the loop and served from the next decision on, which the version
 * it reports shows. Printing is not real-time: a robot would hand the actions to its walk
 * engine instead, and report a version change from another thread. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "fsrl/fsrl.h"

enum { kPeriodNs = 10000000 }; /* 100 Hz */

/* Stands in for the robot's perception: rho [mm], gamma [deg], phi [deg], phaseType. */
static void sense(long tick, double* state) {
  state[0] = 400.0 - (double)(tick % 300);
  state[1] = 10.0;
  state[2] = -20.0;
  state[3] = (double)((tick / 26) % 2); /* a half-step is about 26 ticks */
}

static void log_line(void* user, int level, const char* line) {
  (void)user;
  fprintf(stderr, "deployer (%d): %s\n", level, line);
}

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    fprintf(stderr, "usage: %s MODEL.h5 MODELS_DIR [SECONDS]\n", argv[0]);
    return 2;
  }
  const double seconds = argc == 4 ? atof(argv[3]) : 5.0;
  char error[1024];
  fsrl_deployer_options options;
  fsrl_deployer_options_init(&options);
  options.models_dir = argv[2];
  options.log = log_line;
  fsrl_deployer* deployer = fsrl_deployer_create(argv[1], &options, error, sizeof error);
  if (deployer == NULL) {
    fprintf(stderr, "error: %s\n", error);
    return 1;
  }
  fsrl_reader* reader = fsrl_deployer_reader(deployer, error, sizeof error);
  if (reader == NULL) {
    fprintf(stderr, "error: %s\n", error);
    fsrl_deployer_free(deployer);
    return 1;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    fprintf(stderr, "warning: mlockall: %s (the loop may page-fault)\n", strerror(errno));
  }
  double state[4];
  int32_t actions[64]; /* at most 64 agents in a model file */
  uint64_t served = 0;
  long decided = 0;
  const long ticks = (long)(seconds * 1e9 / kPeriodNs);
  struct timespec next;
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long tick = 0; tick < ticks; ++tick) {
    sense(tick, state);
    uint64_t version = 0;
    /* The served model's agent count: the kick's 3 (vx, vy, vtheta). */
    const int status = fsrl_deployer_decide(deployer, reader, state, 4, actions, 3, &version);
    if (status != FSRL_OK) {
      fprintf(stderr, "decide: %s\n", fsrl_status_string(status)); /* hold the last command */
    } else {
      ++decided;
      if (version != served) {
        printf("tick %ld: deciding with model version %llu (vx action %d)\n", tick,
               (unsigned long long)version, (int)actions[0]);
        fflush(stdout);
        served = version;
      }
    }
    next.tv_nsec += kPeriodNs;
    if (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
  }
  printf("%ld decisions in %ld ticks; last version %llu\n", decided, ticks, (unsigned long long)served);
  fsrl_reader_free(reader);
  fsrl_deployer_free(deployer);
  return 0;
}
