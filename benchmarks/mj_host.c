/* A minimal C host for the machine benchmarks: MuJoCo and the excahyd plugin without Python.
 *
 * Steps a model from a saved state with saved controls and prints the wall time per step of
 * each repetition. Made for two questions the Python rollouts cannot answer: what a C host
 * pays per step (no Python bindings, so no profiler callback unless --timer installs one like
 * theirs), and where the instructions go (run it under
 * `valgrind --tool=callgrind --toggle-collect=mj_step`). Inputs come from
 * `python benchmarks/machine_speed.py MODEL --dump DIR` (docs/benchmarks.md, section 2).
 *
 *   mj_host PLUGIN_LIB MODEL_XML STATE CTRL NSTEP TIMESTEP [REPS] [--timer]
 *
 * STATE: mjSTATE_FULLPHYSICS as float64; CTRL: NSTEP x nu float64; TIMESTEP in s.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* a profiler clock like the one the Python bindings install (milliseconds) */
static mjtNum clock_ms(void) { return 1e3 * now_s(); }

static int read_doubles(const char* path, mjtNum* out, size_t n) {
  FILE* f = fopen(path, "rb");
  if (!f) return -1;
  size_t got = fread(out, sizeof(mjtNum), n, f);
  fclose(f);
  return got == n ? 0 : -1;
}

int main(int argc, char** argv) {
  if (argc < 7) {
    fprintf(stderr, "usage: %s PLUGIN_LIB MODEL_XML STATE CTRL NSTEP TIMESTEP [REPS] [--timer]\n",
            argv[0]);
    return 2;
  }
  int reps = argc > 7 && strcmp(argv[7], "--timer") ? atoi(argv[7]) : 1;
  for (int i = 7; i < argc; i++)
    if (!strcmp(argv[i], "--timer")) mjcb_time = clock_ms;
  mj_loadPluginLibrary(argv[1]);
  char err[1000];
  mjModel* m = mj_loadXML(argv[2], NULL, err, sizeof err);
  if (!m) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  int n = atoi(argv[5]);
  m->opt.timestep = atof(argv[6]);
  int ns = mj_stateSize(m, mjSTATE_FULLPHYSICS);
  mjtNum* s = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)ns);
  mjtNum* c = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)n * (size_t)m->nu);
  if (!s || !c || read_doubles(argv[3], s, (size_t)ns) || read_doubles(argv[4], c, (size_t)n * m->nu)) {
    fprintf(stderr, "cannot read %s (%d values) or %s (%d x %d)\n", argv[3], ns, argv[4], n,
            (int)m->nu);
    return 1;
  }
  mjData* d = mj_makeData(m);
  for (int r = 0; r < reps; r++) {
    mj_setState(m, d, s, mjSTATE_FULLPHYSICS);
    double t0 = now_s();
    for (int i = 0; i < n; i++) {
      memcpy(d->ctrl, c + (size_t)i * m->nu, sizeof(mjtNum) * (size_t)m->nu);
      mj_step(m, d);
    }
    printf("%.3f%s", (now_s() - t0) / n * 1e6, r + 1 < reps ? " " : " us/step\n");
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  free(s);
  free(c);
  return 0;
}
