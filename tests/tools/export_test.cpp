// gleb_export (issue 14, item 8): a run's HDF5 file as a ParaView time series, read back with
// VTK's readers (vtkXMLUtilities for run.pvd, vtkXMLMultiBlockDataReader for each state) and
// compared with the HDF5 datasets value by value: every number must come back bitwise (VTK's
// binary appended data with zlib is lossless; the times are written with 17 digits).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkInformation.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLUtilities.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "launch/inprocess.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;

fs::path Dir() { return fs::temp_directory_path() / ("gleb_export_" + std::to_string(getpid())); }

struct Result {
  int rc;
  std::string out;
};
Result Export(const std::string& args) {
  const std::string cmd = std::string(GLEB_EXPORT) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, ""};
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// The (time, file) entries of a .pvd, read by VTK's XML parser.
std::vector<std::pair<double, std::string>> Collection(const fs::path& pvd) {
  std::vector<std::pair<double, std::string>> v;
  vtkSmartPointer<vtkXMLDataElement> root;
  root.TakeReference(vtkXMLUtilities::ReadElementFromFile(pvd.string().c_str()));
  if (root == nullptr) return v;
  EXPECT_STREQ(root->GetAttribute("type"), "Collection");
  vtkXMLDataElement* c = root->FindNestedElementWithName("Collection");
  if (c == nullptr) return v;
  for (int i = 0; i < c->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* d = c->GetNestedElement(i);
    v.emplace_back(std::strtod(d->GetAttribute("timestep"), nullptr), d->GetAttribute("file"));
  }
  return v;
}

/// The blocks of one state file by name.
std::map<std::string, vtkSmartPointer<vtkPolyData>> Blocks(const fs::path& vtm) {
  vtkNew<vtkXMLMultiBlockDataReader> r;
  r->SetFileName(vtm.string().c_str());
  r->Update();
  std::map<std::string, vtkSmartPointer<vtkPolyData>> m;
  auto* mb = vtkMultiBlockDataSet::SafeDownCast(r->GetOutput());
  if (mb == nullptr) return m;
  for (unsigned k = 0; k < mb->GetNumberOfBlocks(); ++k) {
    // An empty block (the contacts between snapshots) has no file: VTK reads it as no block.
    if (!mb->HasMetaData(k) || mb->GetBlock(k) == nullptr) continue;
    const char* name = mb->GetMetaData(k)->Get(vtkCompositeDataSet::NAME());
    if (name != nullptr) m[name] = vtkPolyData::SafeDownCast(mb->GetBlock(k));
  }
  return m;
}

/// 5 ms of the 159-disk layer: beam rows every 1e-4 s, disk rows every 5e-4 s, snapshots at
/// t = 0 and 0.0033 s (between two disk rows: the logger records it as a row of both).
class Export : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::create_directories(Dir());
    h5_ = new std::string((Dir() / "layer.h5").string());
    const Scene s =
        LoadScene(std::string(GLEB_SOURCE_DIR) + "/scenes/layer_159_chains.toml",
                  {"run.duration=0.005", "output.file=" + *h5_, "output.disk_interval=5e-4",
                   "output.snapshot_times=[0.0,0.0033]", "output.spectrum=false"});
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, s, false), 0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(Dir());
    delete h5_;
  }
  static std::string* h5_;
};
std::string* Export::h5_ = nullptr;

TEST_F(Export, EveryStateComesBackBitwiseFromVtkReaders) {
  const fs::path out = Dir() / "all";
  const Result r = ::gleb::Export(*h5_ + " --vtk " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  auto f = h5::File::Open(*h5_);
  const hid_t id = f.id();
  const auto dt = h5::Read(id, "/dem/time"), ds = h5::Read(id, "/dem/step");
  const auto bs = h5::Read(id, "/beam/step"), bx = h5::Read(id, "/beam/x");
  const auto radius = h5::Read(id, "/dem/radius");
  std::map<long long, std::string> snap;
  for (int k = 0; k < 2; ++k) {
    const std::string g = "/chains/snapshot_000" + std::to_string(k);
    snap[std::llround(h5::ReadAttrDouble(id, g, "step"))] = g;
  }
  const auto states = Collection(out / "run.pvd");
  ASSERT_EQ(states.size(), dt.size());  // 11 disk rows + the off-grid snapshot
  ASSERT_GE(dt.size(), 12u);
  int contacts_seen = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    SCOPED_TRACE("state " + std::to_string(i));
    EXPECT_EQ(states[i].first, dt[i]);
    auto b = Blocks(out / states[i].second);
    ASSERT_TRUE(b["disks"] && b["beam"]);
    // Disks: positions, radius, velocity, omega.
    const auto x = h5::ReadRow(id, "/dem/x", i), y = h5::ReadRow(id, "/dem/y", i);
    const auto vy = h5::ReadRow(id, "/dem/vy", i), om = h5::ReadRow(id, "/dem/omega", i);
    vtkPolyData* d = b["disks"];
    ASSERT_EQ(d->GetNumberOfPoints(), static_cast<vtkIdType>(radius.size()));
    vtkDataArray* rad = d->GetPointData()->GetArray("radius");
    vtkDataArray* vel = d->GetPointData()->GetArray("velocity");
    vtkDataArray* omega = d->GetPointData()->GetArray("omega");
    ASSERT_TRUE(rad && vel && omega);
    for (vtkIdType k = 0; k < d->GetNumberOfPoints(); ++k) {
      double p[3];
      d->GetPoint(k, p);
      ASSERT_EQ(p[0], x[k]);
      ASSERT_EQ(p[1], y[k]);
      ASSERT_EQ(rad->GetTuple1(k), radius[k]);
      ASSERT_EQ(vel->GetComponent(k, 1), vy[k]);
      ASSERT_EQ(omega->GetTuple1(k), om[k]);
    }
    // The beam at the same step.
    const long long step = std::llround(ds[i]);
    size_t row = 0;
    while (row < bs.size() && std::llround(bs[row]) != step) ++row;
    ASSERT_LT(row, bs.size());
    const auto w = h5::ReadRow(id, "/beam/w", row);
    vtkPolyData* beam = b["beam"];
    ASSERT_EQ(beam->GetNumberOfPoints(), static_cast<vtkIdType>(bx.size()));
    ASSERT_EQ(beam->GetNumberOfLines(), 1);
    for (vtkIdType k = 0; k < beam->GetNumberOfPoints(); ++k) {
      double p[3];
      beam->GetPoint(k, p);
      ASSERT_EQ(p[0], bx[k]);
      ASSERT_EQ(p[1], w[k]);
    }
    // Contacts only at the snapshots, each one line with its forces.
    vtkPolyData* c = b["contacts"];
    const auto s = snap.find(step);
    if (s == snap.end()) {
      EXPECT_TRUE(c == nullptr || c->GetNumberOfCells() == 0);
      continue;
    }
    ASSERT_TRUE(c);
    ++contacts_seen;
    const auto fn = h5::Read(id, s->second + "/fn"), ba = h5::Read(id, s->second + "/body_b");
    const auto cx = h5::Read(id, s->second + "/x");
    const auto dx = h5::Read(id, s->second + "/disk_x");
    ASSERT_GT(fn.size(), 40u);  // the placed layer has 53 contacts at t = 0
    ASSERT_EQ(c->GetNumberOfLines(), static_cast<vtkIdType>(fn.size()));
    vtkDataArray* cfn = c->GetCellData()->GetArray("fn");
    ASSERT_TRUE(cfn);
    vtkNew<vtkIdList> pts;
    for (vtkIdType k = 0; k < c->GetNumberOfCells(); ++k) {
      ASSERT_EQ(cfn->GetTuple1(k), fn[k]);
      c->GetCellPoints(k, pts);
      ASSERT_EQ(pts->GetNumberOfIds(), 2);
      double q[3];
      c->GetPoint(pts->GetId(1), q);  // the other disk's centre, or the contact point
      const long ib = std::lround(ba[k]);
      ASSERT_EQ(q[0], ib >= 0 ? dx[ib] : cx[k]);
    }
  }
  EXPECT_EQ(contacts_seen, 2);
}

TEST_F(Export, EveryAndFromPickTheirStatesAndKeepTheSnapshots) {
  const fs::path out = Dir() / "sparse";
  const Result r = ::gleb::Export(*h5_ + " --vtk " + out.string() + " --every 4 --from 0.001");
  ASSERT_EQ(r.rc, 0) << r.out;
  auto f = h5::File::Open(*h5_);
  const auto dt = h5::Read(f.id(), "/dem/time");
  std::vector<double> expect;
  int seen = 0;
  for (double t : dt)
    if (t >= 0.001 - 1e-12 && ((seen++ % 4) == 0 || std::fabs(t - 0.0033) < 1e-9))
      expect.push_back(t);
  const auto states = Collection(out / "run.pvd");
  ASSERT_EQ(states.size(), expect.size());
  for (size_t i = 0; i < states.size(); ++i) EXPECT_EQ(states[i].first, expect[i]);
  EXPECT_LT(states.size(), dt.size() / 2);
}

TEST_F(Export, RefusesToOverwriteAnExportAndNamesBadInput) {
  const fs::path out = Dir() / "twice";
  ASSERT_EQ(::gleb::Export(*h5_ + " --vtk " + out.string() + " --every 100").rc, 0);
  const Result again = ::gleb::Export(*h5_ + " --vtk " + out.string());
  EXPECT_EQ(again.rc, 1);
  EXPECT_NE(again.out.find("run.pvd exists"), std::string::npos) << again.out;
  EXPECT_EQ(Collection(out / "run.pvd").size(), 2u);  // untouched: t = 0 and the snapshot
  const Result forced = ::gleb::Export(*h5_ + " --vtk " + out.string() + " --overwrite");
  EXPECT_EQ(forced.rc, 0) << forced.out;
  EXPECT_GT(Collection(out / "run.pvd").size(), 2u);

  const Result missing = ::gleb::Export((Dir() / "nope.h5").string() + " --vtk " + out.string());
  EXPECT_EQ(missing.rc, 1);
  EXPECT_NE(missing.out.find("nope.h5"), std::string::npos) << missing.out;
  const Result empty = ::gleb::Export(*h5_ + " --vtk " + (Dir() / "e").string() + " --from 9");
  EXPECT_EQ(empty.rc, 1);
  EXPECT_NE(empty.out.find("no recorded state"), std::string::npos) << empty.out;
  EXPECT_EQ(::gleb::Export(*h5_ + " --vtk " + (Dir() / "e").string() + " --from 2 --to 1").rc, 2);
}

}  // namespace
}  // namespace gleb
