// gleb_export: a run's HDF5 file as a ParaView time series, written with Debian's VTK.
//
//   gleb_export RUN.h5 --vtk DIR [--from T] [--to T] [--every K] [--overwrite]
//
// DIR/run.pvd lists one multiblock file per exported state (DIR/state_NNNNN.vtm, its pieces in
// DIR/state_NNNNN/), each with up to three blocks (docs/hdf5_layout.md, "ParaView"):
//   disks     the disks as points (x, y, 0): point data radius, velocity (vx, vy, 0), omega, phi
//   contacts  at the force-chain snapshots: one line per contact (disk-disk: centre to centre;
//             a wall, the floor or the beam: centre to the contact point), cell data fn, ft,
//             body_a, body_b; at other states the block is empty (VTK writes no file for it)
//   beam      the beam's axis as a polyline (x, w, 0): point data w, theta, w_dot, theta_dot
// The exported states are the disk rows (/dem/step; the beam rows of a run without disks),
// every K-th one from T on, plus every snapshot in [from, to]; the beam is taken at the same
// step (a disk row's step is always a beam row's).
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCompositeDataSet.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkInformation.h>
#include <vtkIntArray.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyLine.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLMultiBlockDataWriter.h>
#include <vtkXMLUtilities.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/h5.hpp"

namespace fs = std::filesystem;
using gleb::h5::Exists;
using gleb::h5::Read;
using gleb::h5::ReadRow;

namespace {

vtkNew<vtkDoubleArray> Array(const char* name, int components = 1) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  return a;
}

/// The disks of disk row `row` as vertices.
vtkNew<vtkPolyData> Disks(hid_t f, int64_t row, const std::vector<double>& radius) {
  const auto x = ReadRow(f, "/dem/x", row), y = ReadRow(f, "/dem/y", row);
  const auto vx = ReadRow(f, "/dem/vx", row), vy = ReadRow(f, "/dem/vy", row);
  const auto om = ReadRow(f, "/dem/omega", row), phi = ReadRow(f, "/dem/phi", row);
  const auto n = static_cast<vtkIdType>(radius.size());
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  vtkNew<vtkCellArray> verts;
  auto r = Array("radius"), v = Array("velocity", 3), w = Array("omega"), p = Array("phi");
  vtkNew<vtkIntArray> id;
  id->SetName("disk");
  for (vtkIdType i = 0; i < n; ++i) {
    pts->InsertNextPoint(x[i], y[i], 0.0);
    verts->InsertNextCell(1, &i);
    r->InsertNextValue(radius[i]);
    v->InsertNextTuple3(vx[i], vy[i], 0.0);
    w->InsertNextValue(om[i]);
    p->InsertNextValue(phi[i]);
    id->InsertNextValue(static_cast<int>(i));
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(pts);
  pd->SetVerts(verts);
  for (vtkDataArray* a :
       {static_cast<vtkDataArray*>(r), static_cast<vtkDataArray*>(v), static_cast<vtkDataArray*>(w),
        static_cast<vtkDataArray*>(p), static_cast<vtkDataArray*>(id)})
    pd->GetPointData()->AddArray(a);
  pd->GetPointData()->SetActiveScalars("radius");
  pd->GetPointData()->SetActiveVectors("velocity");
  return pd;
}

/// The contacts of one snapshot group as lines; `group` empty: no cells, the same arrays.
vtkNew<vtkPolyData> Contacts(hid_t f, const std::string& group) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  vtkNew<vtkCellArray> lines;
  auto fn = Array("fn"), ft = Array("ft");
  vtkNew<vtkIntArray> a_id, b_id;
  a_id->SetName("body_a");
  b_id->SetName("body_b");
  if (!group.empty()) {
    const auto a = Read(f, group + "/body_a"), b = Read(f, group + "/body_b");
    const auto cx = Read(f, group + "/x"), cy = Read(f, group + "/y");
    const auto n = Read(f, group + "/fn"), t = Read(f, group + "/ft");
    const auto dx = Read(f, group + "/disk_x"), dy = Read(f, group + "/disk_y");
    const auto disks = static_cast<long>(dx.size());
    for (size_t c = 0; c < a.size(); ++c) {
      const long ia = std::lround(a[c]), ib = std::lround(b[c]);
      if (ia < 0 || ia >= disks || ib >= disks)
        throw std::runtime_error(group + ": contact " + std::to_string(c) + " names disk " +
                                 std::to_string(ia < 0 || ia >= disks ? ia : ib) + " of " +
                                 std::to_string(disks));
      const vtkIdType p0 = pts->InsertNextPoint(dx[ia], dy[ia], 0.0);
      const vtkIdType p1 = ib >= 0 ? pts->InsertNextPoint(dx[ib], dy[ib], 0.0)
                                   : pts->InsertNextPoint(cx[c], cy[c], 0.0);
      const vtkIdType ids[2] = {p0, p1};
      lines->InsertNextCell(2, ids);
      fn->InsertNextValue(n[c]);
      ft->InsertNextValue(t[c]);
      a_id->InsertNextValue(static_cast<int>(ia));
      b_id->InsertNextValue(static_cast<int>(ib));
    }
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(pts);
  pd->SetLines(lines);
  for (vtkDataArray* arr : {static_cast<vtkDataArray*>(fn), static_cast<vtkDataArray*>(ft),
                            static_cast<vtkDataArray*>(a_id), static_cast<vtkDataArray*>(b_id)})
    pd->GetCellData()->AddArray(arr);
  pd->GetCellData()->SetActiveScalars("fn");
  return pd;
}

/// The beam's axis at beam row `row` as one polyline.
vtkNew<vtkPolyData> Beam(hid_t f, int64_t row, const std::vector<double>& x) {
  const auto w = ReadRow(f, "/beam/w", row), th = ReadRow(f, "/beam/theta", row);
  const auto wd = ReadRow(f, "/beam/w_dot", row), thd = ReadRow(f, "/beam/theta_dot", row);
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  auto aw = Array("w"), ath = Array("theta"), awd = Array("w_dot"), athd = Array("theta_dot");
  vtkNew<vtkIdList> ids;
  for (size_t i = 0; i < x.size(); ++i) {
    ids->InsertNextId(pts->InsertNextPoint(x[i], w[i], 0.0));
    aw->InsertNextValue(w[i]);
    ath->InsertNextValue(th[i]);
    awd->InsertNextValue(wd[i]);
    athd->InsertNextValue(thd[i]);
  }
  vtkNew<vtkCellArray> lines;
  lines->InsertNextCell(ids);
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(pts);
  pd->SetLines(lines);
  for (vtkDataArray* a : {static_cast<vtkDataArray*>(aw), static_cast<vtkDataArray*>(ath),
                          static_cast<vtkDataArray*>(awd), static_cast<vtkDataArray*>(athd)})
    pd->GetPointData()->AddArray(a);
  pd->GetPointData()->SetActiveScalars("w");
  return pd;
}

void AddBlock(vtkMultiBlockDataSet* mb, vtkPolyData* pd, const char* name) {
  const unsigned k = mb->GetNumberOfBlocks();
  mb->SetBlock(k, pd);
  mb->GetMetaData(k)->Set(vtkCompositeDataSet::NAME(), name);
}

std::string Number(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", t);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gleb_export: a gleb run's HDF5 file as a ParaView time series (.pvd), via VTK"};
  std::string path, dir;
  double from = 0, to = HUGE_VAL;
  int every = 1;
  bool overwrite = false;
  app.add_option("file", path, "HDF5 file written by logger_node")->required();
  app.add_option("--vtk", dir, "output folder: run.pvd and one state_NNNNN.vtm per state")
      ->required();
  app.add_option("--from", from, "first time exported (s)");
  app.add_option("--to", to, "last time exported (s)");
  app.add_option("--every", every, "every K-th recorded state (snapshots always)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--overwrite", overwrite, "replace an existing export in the folder");
  CLI11_PARSE(app, argc, argv);
  if (!(from <= to)) {
    std::fprintf(stderr, "gleb_export: --from %g is after --to %g\n", from, to);
    return 2;
  }
  try {
    auto file = gleb::h5::File::Open(path);
    const hid_t f = file.id();
    const bool dem = Exists(f, "/dem/x"), beam = Exists(f, "/beam/w");
    if (!dem && !beam)
      throw std::runtime_error(path + " has neither /dem nor /beam: nothing to export");
    const auto rows_t = Read(f, dem ? "/dem/time" : "/beam/time");
    const auto rows_s = Read(f, dem ? "/dem/step" : "/beam/step");
    std::map<long long, int64_t> beam_row;  // step -> beam row
    std::vector<double> bx;
    if (beam) {
      const auto bs = Read(f, "/beam/step");
      for (size_t i = 0; i < bs.size(); ++i) beam_row[std::llround(bs[i])] = int64_t(i);
      bx = Read(f, "/beam/x");
    }
    const std::vector<double> radius = dem ? Read(f, "/dem/radius") : std::vector<double>{};
    std::map<long long, std::string> snapshot;  // step -> chains group
    for (int k = 0; k < 100000; ++k) {
      char g[64];
      std::snprintf(g, sizeof g, "/chains/snapshot_%04d", k);
      if (!Exists(f, g)) break;
      snapshot[std::llround(gleb::h5::ReadAttrDouble(f, g, "step"))] = g;
    }

    fs::create_directories(dir);
    const fs::path pvd = fs::path(dir) / "run.pvd";
    if (fs::exists(pvd) && !overwrite)
      throw std::runtime_error(pvd.string() +
                               " exists: an earlier export (use --overwrite to replace it)");
    if (overwrite)
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("state_", 0) == 0) fs::remove_all(e.path());
      }

    vtkNew<vtkXMLDataElement> root, collection;
    root->SetName("VTKFile");
    root->SetAttribute("type", "Collection");
    root->SetAttribute("version", "0.1");
    root->SetAttribute("byte_order", "LittleEndian");
    collection->SetName("Collection");
    root->AddNestedElement(collection);
    int exported = 0, with_contacts = 0, seen = 0;
    for (size_t r = 0; r < rows_t.size(); ++r) {
      const double t = rows_t[r];
      if (t < from - 1e-12 || t > to + 1e-12) continue;
      const long long step = std::llround(rows_s[r]);
      const auto snap = snapshot.find(step);
      const bool take = (seen++ % every) == 0 || snap != snapshot.end();
      if (!take) continue;
      vtkNew<vtkMultiBlockDataSet> mb;
      if (dem) {
        AddBlock(mb, Disks(f, int64_t(r), radius), "disks");
        AddBlock(mb, Contacts(f, snap != snapshot.end() ? snap->second : ""), "contacts");
        with_contacts += snap != snapshot.end();
      }
      if (beam) {
        const auto b = beam_row.find(step);
        if (b == beam_row.end())
          throw std::runtime_error(path + ": disk row " + std::to_string(r) + " (step " +
                                   std::to_string(step) + ") has no beam row");
        AddBlock(mb, Beam(f, b->second, bx), "beam");
      }
      vtkNew<vtkFieldData> fd;
      auto time = Array("TimeValue");
      time->InsertNextValue(t);
      fd->AddArray(time);
      mb->SetFieldData(fd);
      char name[32];
      std::snprintf(name, sizeof name, "state_%05d.vtm", exported);
      vtkNew<vtkXMLMultiBlockDataWriter> w;
      w->SetFileName((fs::path(dir) / name).string().c_str());
      w->SetInputData(mb);
      w->SetDataModeToAppended();
      if (w->Write() != 1)
        throw std::runtime_error("VTK could not write " + (fs::path(dir) / name).string());
      vtkNew<vtkXMLDataElement> ds;
      ds->SetName("DataSet");
      ds->SetAttribute("timestep", Number(t).c_str());
      ds->SetAttribute("group", "");
      ds->SetAttribute("part", "0");
      ds->SetAttribute("file", name);
      collection->AddNestedElement(ds);
      ++exported;
    }
    if (exported == 0)
      throw std::runtime_error(path + ": no recorded state in [" + Number(from) + ", " +
                               Number(to) + "] s");
    vtkIndent indent;
    if (vtkXMLUtilities::WriteElementToFile(root, pvd.string().c_str(), &indent) != 1)
      throw std::runtime_error("VTK could not write " + pvd.string());
    std::printf(
        "gleb_export: %d states (%d with contacts) from %s to %s: open it in ParaView; "
        "disks are points with 'radius' (Glyph: sphere, scale by radius, factor 2)\n",
        exported, with_contacts, path.c_str(), pvd.string().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_export: %s\n", e.what());
    return 1;
  }
}
