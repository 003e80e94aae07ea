// Checkpoints (common/checkpoint.hpp, docs/checkpoint.md): the archive refuses what is not its
// own, the scene refuses intervals the run cannot checkpoint at, and a DEM saved and loaded
// into a new system steps on bitwise as the one that never stopped (1 and 2 threads, with the
// beam, rolling resistance and tangential histories of the 159-disk layer).
#include "common/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/scene.hpp"
#include "dem_node/dem.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;
const std::string kSrc = GLEB_SOURCE_DIR;

fs::path TempDir(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("gleb_ckpt_" + tag + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// The shipped 159-disk layer writing under `dir`, with overrides.
Scene Layer(const fs::path& dir, std::vector<std::string> ov) {
  ov.push_back("output.file=\"" + (dir / "layer.h5").string() + "\"");
  return LoadScene(kSrc + "/scenes/layer_159.toml", ov);
}

std::string Error(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, ArchiveRoundTripAndItsRefusals) {
  const fs::path dir = TempDir("archive");
  const Scene s = Layer(dir, {"output.checkpoint_interval=1e-3"});
  ASSERT_EQ(s.checkpoint_every, 500);
  const std::vector<double> v = {1.5, -0.0, 1e-300, 3.0};
  {
    ckpt::Writer w(s, 500, "dem_node");
    w.Vec("v", v);
    w.Scalar("n", int64_t{42});
    w.Str("s", "text");
    w.Commit();
  }
  {
    ckpt::Reader r(s, 500, "dem_node");
    std::vector<double> got;
    r.Vec("v", &got);
    EXPECT_EQ(got, v);
    EXPECT_EQ(r.Scalar<int64_t>("n"), 42);
    EXPECT_EQ(r.Str("s"), "text");
    r.Done();
  }
  // A name this build does not expect, a size, an element type, leftovers: each named.
  EXPECT_NE(Error([&] {
              ckpt::Reader(s, 500, "dem_node").Scalar<int>("w");
            }).find("holds 'v' where this build expects 'w'"),
            std::string::npos);
  EXPECT_NE(Error([&] {
              ckpt::Reader r(s, 500, "dem_node");
              double x[3];
              r.Get("v", x, 3);
            }).find("'v' holds 4 values, this run has 3"),
            std::string::npos);
  EXPECT_NE(Error([&] {
              ckpt::Reader r(s, 500, "dem_node");
              std::vector<float> f;
              r.Vec("v", &f);
            }).find("elements of 8 bytes"),
            std::string::npos);
  EXPECT_NE(Error([&] { ckpt::Reader(s, 500, "dem_node").Done(); }).find("left unread"),
            std::string::npos);
  // Another node's, another step's, another scene's file; a truncated one; a missing one.
  EXPECT_NE(Error([&] { ckpt::Reader(s, 500, "fem_node"); }).find("cannot open"),
            std::string::npos);
  const std::string file = ckpt::NodeFile(s, 500, "dem_node");
  fs::copy_file(file, ckpt::NodeFile(s, 500, "fem_node"));
  EXPECT_NE(Error([&] { ckpt::Reader(s, 500, "fem_node"); }).find("not fem_node's file"),
            std::string::npos);
  const Scene other = Layer(dir, {"output.checkpoint_interval=1e-3", "dem.contact.friction=0.5"});
  EXPECT_NE(Error([&] { ckpt::Reader(other, 500, "dem_node"); }).find("the scene changed since"),
            std::string::npos);
  fs::resize_file(file, fs::file_size(file) - 5);
  EXPECT_NE(Error([&] { ckpt::Reader(s, 500, "dem_node"); }).find("truncated or damaged"),
            std::string::npos);
  // Complete only where every node has its file.
  EXPECT_EQ(ckpt::LastComplete(s, {"dem_node"}), -1);  // the only one is truncated
  fs::remove_all(dir);
}

TEST(Checkpoint, LastCompleteNeedsEveryNodeAndPruneKeepsTwo) {
  const fs::path dir = TempDir("complete");
  const Scene s = Layer(dir, {"output.checkpoint_interval=1e-3"});
  for (int64_t k : {500, 1000, 1500, 2000}) {
    for (const char* n : {"dem_node", "fem_node"}) {
      if (k == 2000 && std::string(n) == "fem_node") continue;  // the FEM has not written yet
      ckpt::Writer w(s, k, n);
      w.Commit();
      ckpt::Prune(s, k, n);
    }
  }
  EXPECT_EQ(ckpt::LastComplete(s, {"dem_node", "fem_node"}), 1500);
  EXPECT_EQ(ckpt::LastComplete(s, {"dem_node"}), 2000);
  // dem_node kept 1000, 1500, 2000; fem_node 500, 1000, 1500 (pruned at its last write).
  EXPECT_FALSE(fs::exists(ckpt::NodeFile(s, 500, "dem_node")));
  EXPECT_TRUE(fs::exists(ckpt::NodeFile(s, 500, "fem_node")));
  EXPECT_TRUE(fs::exists(ckpt::NodeFile(s, 1000, "dem_node")));
  fs::remove_all(dir);
}

TEST(Checkpoint, TheSceneRefusesIntervalsItCannotCheckpointAt) {
  const fs::path dir = TempDir("scene");
  const auto err = [&](std::vector<std::string> ov) {
    return Error([&] { Layer(dir, std::move(ov)); });
  };
  EXPECT_NE(err({"output.checkpoint_interval=1.5e-4"})
                .find("not a whole multiple of "
                      "output.interval"),
            std::string::npos);
  EXPECT_NE(err({"output.checkpoint_interval=1e-5", "output.interval=2e-6"})
                .find("fewer than coupling.horizon"),
            std::string::npos);
  EXPECT_NE(err({"output.checkpoint_interval=1e-3", "output.confirm=false"})
                .find("needs output.confirm = true"),
            std::string::npos);
  EXPECT_NE(err({"output.checkpoint_interval=1e-3", "output.enabled=false"})
                .find("needs output.enabled = true"),
            std::string::npos);
  EXPECT_EQ(Layer(dir, {"output.checkpoint_interval=1e-3"}).checkpoint_every, 500);
  fs::remove_all(dir);
}

/// Every disk's positions and velocities, in disk order.
std::vector<double> State(const dem::DemSystem& d) {
  std::vector<double> v;
  for (int i = 0; i < d.num_disks(); ++i) {
    v.insert(v.end(), {d.x()[i], d.y()[i], d.phi()[i]});
    for (int k = 0; k < 3; ++k) v.push_back(d.velocity(k, i));
  }
  return v;
}

void ExpectSavedAndLoadedStepsOnBitwise(int threads) {
  const fs::path dir = TempDir("dem" + std::to_string(threads));
  const Scene s =
      Layer(dir, {"output.checkpoint_interval=1e-3", "dem.threads=" + std::to_string(threads)});
  const dem::BeamGeometry g = dem::UniformBeamGeometry(s);
  dem::BeamKinematics beam;
  beam.u = beam.v = Eigen::VectorXd::Zero(2 * static_cast<int>(g.x.size()));
  dem::BeamWindow bw;
  bw.start = beam;
  dem::DemSystem a(s, g);
  a.PlaceInitial(beam);
  // Settle 400 windows (contacts form, lists rebuild, histories grow), then save.
  int64_t k = 0;
  for (; k < 400; ++k) a.Window(s.time(k), bw);
  {
    ckpt::Writer w(s, 500, "dem_node");
    a.Save(w);
    w.Commit();
  }
  dem::DemSystem b(s, g);  // as a resumed dem_node builds it: not placed, loaded
  {
    ckpt::Reader r(s, 500, "dem_node");
    b.Load(r);
    r.Done();
  }
  ASSERT_EQ(State(a), State(b));
  std::vector<double> la, lb;
  for (int64_t j = k; j < k + 300; ++j) {
    const dem::WindowResult ra = a.Window(s.time(j), bw), rb = b.Window(s.time(j), bw);
    ASSERT_TRUE(ra.load == rb.load) << "window " << j;
    ASSERT_EQ(ra.max_overlap, rb.max_overlap) << "window " << j;
  }
  EXPECT_EQ(State(a), State(b));
  EXPECT_EQ(a.Contacts().size(), b.Contacts().size());
  EXPECT_EQ(a.impulses().floor_y, b.impulses().floor_y);
  EXPECT_EQ(a.impulses().beam_y, b.impulses().beam_y);
  EXPECT_GT(a.neighbors().num_pairs(), 300);
  fs::remove_all(dir);
}

TEST(Checkpoint, ADemSavedAndLoadedStepsOnBitwiseOneThread) {
  ExpectSavedAndLoadedStepsOnBitwise(1);
}
TEST(Checkpoint, ADemSavedAndLoadedStepsOnBitwiseTwoThreads) {
  ExpectSavedAndLoadedStepsOnBitwise(2);
}

TEST(Checkpoint, ALoadIntoAnotherThreadCountIsRefused) {
  const fs::path dir = TempDir("threads");
  const Scene s1 = Layer(dir, {"output.checkpoint_interval=1e-3"});
  const dem::BeamGeometry g = dem::UniformBeamGeometry(s1);
  dem::DemSystem a(s1, g);
  {
    ckpt::Writer w(s1, 500, "dem_node");
    a.Save(w);
    w.Commit();
  }
  Scene s2 = Layer(dir, {"output.checkpoint_interval=1e-3", "dem.threads=2"});
  s2.hash = s1.hash;  // (the scene hash check would refuse it first)
  dem::DemSystem b(s2, g);
  ckpt::Reader r(s2, 500, "dem_node");
  EXPECT_NE(Error([&] { b.Load(r); }).find("DEM threads 1, this run has 2"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gleb
