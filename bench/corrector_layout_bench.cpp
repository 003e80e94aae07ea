// The Gear corrector pass of DemSystem::Run (dem::GearCorrect, with the y pass's gravity and
// displacement check) on 2385 disks, 1 thread against 2 threads, for three memory layouts of
// the per-disk arrays, printed side by side:
//   shared  - each array holds all disks, thread 0 takes the first half, thread 1 the second
//             (the layout of DemSystem today: block edges on cache lines);
//   gap     - the same, with 4 KB between the two halves and after each array, so that no
//             4 KB page holds data of both threads;
//   private - each thread has arrays of its own.
// On this machine the pass runs about ×1.8 faster on 2 threads with the gap or private arrays,
// but only ×1.0-1.3 with shared arrays (docs/dem_step.md: the corrector is the part of the DEM
// step that does not scale). The hardware prefetchers work within 4 KB pages, which is the
// likely reason.
//   build/bench/corrector_layout_bench [--disks N] [--steps N] [--repeat N]
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "dem_node/aligned.hpp"
#include "dem_node/integrator.hpp"

using namespace gleb;

namespace {

constexpr int kArrays = 6 * 3 + 3 + 5;  // q0..q5 per DOF, f per DOF, im, iI, m, x0, y0
constexpr int kGap = 512;               // doubles: 4 KB

/// One thread's view: a pointer per array (indexed by disk) and its disks [b, e).
struct View {
  double* a[kArrays];
  int b = 0, e = 0;
};

struct Layout {
  const char* name;
  int threads;
  std::vector<dem::Doubles> store;
  View view[2];
};

void Fill(dem::Doubles* v, size_t size) {
  v->assign(size, 0.0);
  for (size_t i = 0; i < size; ++i) (*v)[i] = 1e-6 * static_cast<double>(i % 997);
}

/// mode 0 shared, 1 gap, 2 private.
Layout Make(const char* name, int n, int threads, int mode) {
  Layout l{name, threads, {}, {}};
  const int h = threads == 1 ? n : n / 2 / 8 * 8;
  const int shift = mode == 1 ? kGap : 0, tail = mode == 1 ? kGap : 0;
  const int copies = mode == 2 ? threads : 1;
  l.store.resize(static_cast<size_t>(kArrays) * copies);
  for (auto& v : l.store) Fill(&v, static_cast<size_t>(n + shift + tail));
  for (int t = 0; t < threads; ++t) {
    View& w = l.view[t];
    const int c = mode == 2 ? t : 0;
    for (int k = 0; k < kArrays; ++k) w.a[k] = l.store[static_cast<size_t>(c) * kArrays + k].data();
    w.b = t == 0 ? 0 : h + shift;
    w.e = t == 0 ? h : n + shift;
    if (mode == 2 && t == 1) w.b = h, w.e = n;  // its own arrays, the same indices
  }
  return l;
}

/// One step of disks [b, e): x, angle, y (with gravity and the displacement check), predicting.
double Step(const View& w) {
  double moved = 0, chk = 0;
  dem::PassExtras ex;
  ex.m = w.a[23], ex.g = 9.81, ex.x = w.a[0], ex.x0 = w.a[24], ex.y0 = w.a[25], ex.moved = &moved;
  for (const int d : {0, 2, 1}) {
    double* q[6];
    for (int k = 0; k < 6; ++k) q[k] = w.a[6 * d + k];
    const int kind = d == 1 ? dem::kYPass : dem::kPlain;
    chk += dem::GearCorrect(q, w.a[18 + d], w.a[d == 2 ? 22 : 21], 1e-13, true, kind, ex, w.b, w.e);
  }
  return chk + moved;
}

/// Microseconds per step over `steps` steps, with a barrier per step as in DemSystem::Run.
double Time(const Layout& l, int steps) {
  double t0 = 0, t1 = 0, sink = 0;
#pragma omp parallel num_threads(l.threads) reduction(+ : sink)
  {
    const View& w = l.view[omp_get_thread_num()];
#pragma omp barrier
#pragma omp master
    t0 = omp_get_wtime();
    for (int s = 0; s < steps; ++s) {
      sink += Step(w);
#pragma omp barrier
    }
#pragma omp master
    t1 = omp_get_wtime();
  }
  if (sink == 1.25) std::printf(" ");  // keep the work
  return (t1 - t0) / steps * 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 2385, steps = 4000, repeat = 15;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--disks")) n = std::max(64, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--steps")) steps = std::max(1, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--repeat")) repeat = std::max(1, std::atoi(argv[i + 1]));
  }
  std::vector<Layout> ls;
  ls.push_back(Make("1 thread, all disks", n, 1, 0));
  ls.push_back(Make("2 threads, shared arrays", n, 2, 0));
  ls.push_back(Make("2 threads, halves 4 KB apart", n, 2, 1));
  ls.push_back(Make("2 threads, private arrays", n, 2, 2));
  std::vector<std::vector<double>> t(ls.size());
  for (int r = 0; r < repeat; ++r)  // interleaved, so that a slow spell hits every layout
    for (size_t k = 0; k < ls.size(); ++k) t[k].push_back(Time(ls[k], steps));
  std::printf(
      "Gear corrector pass (dem::GearCorrect, 3 DOFs, predicting), %d disks, best (median) of %d "
      "runs of %d steps\n%-30s %10s %12s %10s\n",
      n, repeat, steps, "layout", "best us", "median us", "vs 1 thr");
  double base = 0;
  for (size_t k = 0; k < ls.size(); ++k) {
    std::sort(t[k].begin(), t[k].end());
    if (k == 0) base = t[k][0];
    std::printf("%-30s %10.2f %12.2f %10.2f\n", ls[k].name, t[k][0], t[k][t[k].size() / 2],
                base / t[k][0]);
  }
  return 0;
}
