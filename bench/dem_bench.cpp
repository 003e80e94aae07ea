// DEM throughput on the Table-1 layers (issue 3): particle-steps per second on the settled
// layer, with and without rolling resistance, on 1 and 2 threads, printed side by side.
// The beam is held straight and rigid (explicit beam kinematics = 0): this measures the DEM.
//   build/bench/dem_bench [--steps N] [--settle N] [--integrator gear5|velocity-verlet]
//                         [--disks 2385|159] [--threads 1|2] [--rolling 0|1]  (one case only)
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "common/scene.hpp"
#include "dem_node/dem.hpp"

using namespace gleb;

namespace {

std::string Read(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string Set(std::string s, const std::string& key_line_prefix, const std::string& repl) {
  const size_t p = s.find(key_line_prefix);
  const size_t e = s.find('\n', p);
  return s.replace(p, e - p, repl);
}

struct Result {
  double psps;      // particle-steps per second
  double contacts;  // disk-disk pairs in contact per disk
  double build_frac;
};

Result Measure(const std::string& text, int settle, int steps) {
  const Scene s = ParseScene(text, "bench.toml");
  dem::BeamGeometry g;
  for (int i = 0; i <= s.beam.elements; ++i) g.x.push_back(s.beam.length * i / s.beam.elements);
  g.half_thickness = s.beam.thickness / 2;
  dem::DemSystem d(s, g);
  dem::BeamWindow bw;
  bw.start.u = Eigen::VectorXd::Zero(2 * g.num_nodes());
  bw.start.v = bw.start.u;
  d.PlaceInitial(bw.start);
  const int per = s.substeps;
  for (int k = 0; k < settle / per; ++k) d.Window(k * s.window, bw);
  const auto b0 = d.neighbors().builds();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps / per; ++k) d.Window(k * s.window, bw);
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int touching = 0;
  const auto& nl = d.neighbors();
  for (int i = 0; i < d.num_disks(); ++i)
    for (int k = nl.start_[i]; k < nl.start_[i + 1]; ++k) {
      const int j = nl.j_[k];
      const double dx = d.x()[i] - d.x()[j], dy = d.y()[i] - d.y()[j],
                   rs = d.radius(i) + d.radius(j);
      touching += dx * dx + dy * dy < rs * rs;
    }
  return {static_cast<double>(d.num_disks()) * (steps / per) * per / el,
          2.0 * touching / d.num_disks(), static_cast<double>(nl.builds() - b0) / steps};
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 20000, settle = 20000, only_disks = 0, only_threads = 0, only_roll = -1;
  std::string integ = "gear5", src = GLEB_SOURCE_DIR;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--settle")) settle = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--integrator")) integ = argv[i + 1];
    if (!std::strcmp(argv[i], "--disks")) only_disks = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) only_threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--rolling")) only_roll = std::atoi(argv[i + 1]);
  }
  std::printf("DEM throughput, Table-1 layers, %s, dt from the scene, %d settle + %d timed steps\n",
              integ.c_str(), settle, steps);
  std::printf("%-7s %-18s %-8s %14s %10s %12s %14s\n", "disks", "rolling", "threads",
              "Mpart-steps/s", "vs 1 thr", "contacts/dk", "rebuilds/step");
  double base2385[2] = {0, 0}, base159 = 0;
  for (int n : {2385, 159}) {
    if (only_disks && n != only_disks) continue;
    std::string t = Read(src + "/scenes/layer_" + std::to_string(n) + ".toml");
    t = Set(t, "integrator =", "integrator = \"" + integ + "\"");
    for (int roll = 1; roll >= 0; --roll) {
      if (only_roll >= 0 && roll != only_roll) continue;
      std::string tr = Set(t, "rolling =", roll ? "rolling = \"constant\"" : "rolling = \"none\"");
      for (int th : {1, 2}) {
        if ((n == 159 && th == 2) || (only_threads && th != only_threads)) continue;
        std::string tt = Set(tr, "dt =", "dt = 4e-7\nthreads = " + std::to_string(th));
        const Result r = Measure(tt, settle, steps);
        double ratio = 1;
        if (n == 2385 && th == 1) base2385[roll] = r.psps;
        if (n == 2385 && th == 2) ratio = r.psps / base2385[roll];
        if (n == 159 && roll == 1) base159 = r.psps;
        std::printf("%-7d %-18s %-8d %14.2f %10.2f %12.2f %14.5f\n", n,
                    roll ? "mu_r = 0.03" : "none", th, r.psps / 1e6, ratio, r.contacts,
                    r.build_frac);
      }
    }
  }
  std::printf("cost per particle-step, 159 vs 2385 disks (1 thread, rolling): %.3f\n",
              base2385[1] / base159);
  std::printf(
      "LAMMPS granular reference (issue 3): ~4-5 Mpart-steps/s on one core; target >= 15\n");
  return 0;
}
