#include "baseline/simplification_hierarchy.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModBaseT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include "baseline/baseline_support.h"
#include "errors/errors.h"
#include "hierarchy/random.h"
#include "mesh/surface_mesh.h"

namespace stipple {
namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// Where a jittered vertex lies on the input mesh.
struct SurfacePoint {
  uint32_t face = 0;
  double u = 0, v = 0;
};

// A binary decimater module that allows every collapse and records, just before each one, the
// removed vertex and its mean incident edge length: the removal order is the hierarchy.
template <class MeshT>
class ModRecorderT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModRecorderT, MeshT, Recorder);

  explicit ModRecorderT(MeshT& mesh) : Base(mesh, true) {}

  void preprocess_collapse(const CollapseInfo& ci) override {
    removed.push_back(uint32_t(ci.v0.idx()));
    edge_length.push_back(mean_edge_length(Base::mesh(), ci.v0));
  }

  static double mean_edge_length(const MeshT& m, typename MeshT::VertexHandle v) {
    double sum = 0;
    int n = 0;
    const auto p = m.point(v);
    for (auto w : m.vv_range(v)) {
      sum += double((m.point(w) - p).norm());
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  }

  std::vector<uint32_t> removed;
  std::vector<double> edge_length;
};

double triangle_area(const SurfaceMesh& m, size_t t) {
  const auto& tri = m.triangles[t];
  const Vec3& a = m.positions[tri[0]];
  return 0.5 * norm(cross(m.positions[tri[1]] - a, m.positions[tri[2]] - a));
}

// 1-to-4 split of every triangle; midpoints are shared between the two triangles of an edge (found
// by sorting the edge keys, not by a map) and carry their barycentrics on the input face along.
SurfaceMesh split_1_to_4(const SurfaceMesh& m) {
  const size_t nt = m.triangles.size();
  std::vector<std::pair<uint64_t, uint32_t>> keys(3 * nt);  // (edge key, 3 * triangle + corner)
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      uint64_t a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys[3 * t + k] = {(a << 32) | b, uint32_t(3 * t + k)};
    }
  }
  std::sort(keys.begin(), keys.end());
  SurfaceMesh out;
  out.positions = m.positions;
  std::vector<uint32_t> mid(3 * nt);
  for (size_t i = 0; i < keys.size(); ++i) {
    if (i == 0 || keys[i].first != keys[i - 1].first) {
      const uint32_t a = uint32_t(keys[i].first >> 32), b = uint32_t(keys[i].first);
      out.positions.push_back((m.positions[a] + m.positions[b]) * 0.5);
    }
    mid[keys[i].second] = uint32_t(out.positions.size() - 1);
  }
  out.triangles.reserve(4 * nt);
  out.input_face.reserve(4 * nt);
  out.corner_uv.reserve(4 * nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto [a, b, c] = m.triangles[t];
    const uint32_t ab = mid[3 * t], bc = mid[3 * t + 1], ca = mid[3 * t + 2];
    const auto& uv = m.corner_uv[t];
    auto half = [](const std::array<double, 2>& x, const std::array<double, 2>& y) {
      return std::array<double, 2>{(x[0] + y[0]) * 0.5, (x[1] + y[1]) * 0.5};
    };
    const auto uab = half(uv[0], uv[1]), ubc = half(uv[1], uv[2]), uca = half(uv[2], uv[0]);
    out.triangles.push_back({a, ab, ca});
    out.corner_uv.push_back({uv[0], uab, uca});
    out.triangles.push_back({ab, b, bc});
    out.corner_uv.push_back({uab, uv[1], ubc});
    out.triangles.push_back({ca, bc, c});
    out.corner_uv.push_back({uca, ubc, uv[2]});
    out.triangles.push_back({ab, bc, ca});
    out.corner_uv.push_back({uab, ubc, uca});
    for (int i = 0; i < 4; ++i) out.input_face.push_back(m.input_face[t]);
  }
  return out;
}

size_t count_referenced(const SurfaceMesh& m, std::vector<uint32_t>& degree) {
  degree.assign(m.positions.size(), 0);
  for (const auto& tri : m.triangles)
    for (uint32_t v : tri) ++degree[v];
  return size_t(std::count_if(degree.begin(), degree.end(), [](uint32_t d) { return d > 0; }));
}

double median(std::vector<double>& x) {
  if (x.empty()) return 0.0;
  const size_t mid = x.size() / 2;
  std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(mid), x.end());
  return x[mid];
}

void validate(const TriangleMesh& input, const SimplificationParams& p) {
  if (p.target_points < 1) throw InvalidInput("simplification: target_points must be >= 1");
  if (!(p.jitter >= 0.0 && p.jitter < 1.0))
    throw InvalidInput("simplification: jitter must be in [0, 1)");
  if (input.triangles.empty()) throw InvalidInput("simplification: the mesh has no triangles");
  for (const auto& tri : input.triangles)
    for (uint32_t v : tri)
      if (v >= input.positions.size())
        throw InvalidInput("simplification: triangle index " + std::to_string(v) + " out of range");
}

// Working mesh without zero-area triangles: they would give the jitter nowhere to go.
SurfaceMesh nondegenerate_working_mesh(const TriangleMesh& input) {
  SurfaceMesh work = make_surface_mesh(input);
  SurfaceMesh kept;
  kept.positions = std::move(work.positions);
  for (size_t t = 0; t < work.triangles.size(); ++t) {
    const Vec3 a = kept.positions[work.triangles[t][0]];
    const Vec3 e1 = kept.positions[work.triangles[t][1]] - a;
    const Vec3 e2 = kept.positions[work.triangles[t][2]] - a;
    if (sqnorm(cross(e1, e2)) <= 0.0) continue;
    kept.triangles.push_back(work.triangles[t]);
    kept.input_face.push_back(work.input_face[t]);
    kept.corner_uv.push_back(work.corner_uv[t]);
  }
  if (kept.triangles.empty())
    throw InvalidInput("simplification: every triangle of the mesh is degenerate");
  return kept;
}

// Jitter: move each vertex along one random incident triangle (t, its corner c, the other two
// corners b and d) to v + jitter (s (b - v) + w (d - v)) with (s, w) uniform on the unit
// triangle. The point stays in t, so its input face and barycentrics follow from t's corner uvs.
std::vector<SurfacePoint> jitter_vertices(const SurfaceMesh& work,
                                          const std::vector<uint32_t>& degree,
                                          const SimplificationParams& p) {
  // Incident triangles per vertex (CSR), for the choice of face.
  const size_t nv = work.positions.size();
  std::vector<uint32_t> inc_offset(nv + 1, 0), inc(3 * work.triangles.size());
  for (size_t v = 0; v < nv; ++v) inc_offset[v + 1] = inc_offset[v] + degree[v];
  std::vector<uint32_t> fill(inc_offset.begin(), inc_offset.end() - 1);
  for (size_t t = 0; t < work.triangles.size(); ++t)
    for (uint32_t v : work.triangles[t]) inc[fill[v]++] = uint32_t(t);
  Rng rng(p.seed);
  std::vector<SurfacePoint> where(nv);
  for (size_t v = 0; v < nv; ++v) {
    if (degree[v] == 0) continue;
    const uint32_t t = inc[inc_offset[v] + rng.below(degree[v])];
    const auto& tri = work.triangles[t];
    const int c = tri[0] == v ? 0 : (tri[1] == v ? 1 : 2);
    double s = rng.uniform(), w = rng.uniform();
    if (s + w > 1.0) {
      s = 1.0 - s;
      w = 1.0 - w;
    }
    const double wb = p.jitter * s, wd = p.jitter * w, wc = 1.0 - wb - wd;
    const auto& uv = work.corner_uv[t];
    const auto& uc = uv[c];
    const auto& ub = uv[(c + 1) % 3];
    const auto& ud = uv[(c + 2) % 3];
    SurfacePoint sp;
    sp.face = work.input_face[t];
    sp.u = std::clamp(wc * uc[0] + wb * ub[0] + wd * ud[0], 0.0, 1.0);
    sp.v = std::clamp(wc * uc[1] + wb * ub[1] + wd * ud[1], 0.0, 1.0 - sp.u);
    where[v] = sp;
  }
  return where;
}

// The OpenMesh mesh of the referenced, jittered vertices; om_to_work maps its vertices back.
// Faces OpenMesh refuses (complex edges) are left out of the simplification; their vertices stay
// in the point set (as survivors when no other face holds them).
void build_om_mesh(const TriangleMesh& input, const SurfaceMesh& work,
                   const std::vector<uint32_t>& degree, const std::vector<SurfacePoint>& where,
                   size_t referenced, OmMesh& mesh, std::vector<uint32_t>& om_to_work) {
  const size_t nv = work.positions.size();
  std::vector<OmMesh::VertexHandle> work_to_om(nv);
  om_to_work.reserve(referenced);
  mesh.reserve(referenced, 3 * work.triangles.size() / 2 + 3, work.triangles.size());
  for (size_t v = 0; v < nv; ++v) {
    if (degree[v] == 0) continue;
    const Vec3 q = baseline::point_on_face(input, where[v].face, where[v].u, where[v].v);
    work_to_om[v] = mesh.add_vertex(OmMesh::Point(float(q.x), float(q.y), float(q.z)));
    om_to_work.push_back(uint32_t(v));
  }
  const bool log_was_enabled = ::omerr().is_enabled();
  ::omerr().disable();
  for (const auto& tri : work.triangles) {
    mesh.add_face(work_to_om[tri[0]], work_to_om[tri[1]], work_to_om[tri[2]]);
  }
  if (log_was_enabled) ::omerr().enable();
}

// Decimates to kSurvivors vertices; order = survivors (vertex order), then the reverse removal
// order, with each point's raw radius (mean edge length at removal).
int64_t decimate_order(OmMesh& mesh, std::vector<uint32_t>& order,
                       std::vector<double>& raw_radius) {
  using Decimater = OpenMesh::Decimater::DecimaterT<OmMesh>;
  Decimater decimater(mesh);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  ModRecorderT<OmMesh>::Handle recorder;
  decimater.add(quadric);
  decimater.add(recorder);
  decimater.module(quadric).unset_max_err();
  if (!decimater.initialize()) throw Internal("simplification: the decimater did not initialise");
  constexpr size_t kSurvivors = 10;
  const int64_t collapses = int64_t(decimater.decimate_to(kSurvivors));
  const auto& rec = decimater.module(recorder);
  order.reserve(mesh.n_vertices());
  raw_radius.reserve(mesh.n_vertices());
  for (auto vh : mesh.vertices()) {
    if (mesh.status(vh).deleted()) continue;
    order.push_back(uint32_t(vh.idx()));
    raw_radius.push_back(ModRecorderT<OmMesh>::mean_edge_length(mesh, vh));
  }
  for (size_t i = rec.removed.size(); i-- > 0;) {
    order.push_back(rec.removed[i]);
    raw_radius.push_back(rec.edge_length[i]);
  }
  return collapses;
}

// One radius per level: the median edge length at removal of its points, never larger than the
// level above, so radii are non-increasing and every level prefix is a radius prefix.
std::vector<float> level_radii(const std::vector<int32_t>& level, const std::vector<double>& raw,
                               size_t n, double surface_area) {
  std::vector<float> level_radius(n > 0 ? size_t(level[0]) + 1 : 0, 0.0f);
  double previous = 0;
  size_t i = 0;
  for (int l = n > 0 ? level[0] : -1; l >= 0; --l) {
    std::vector<double> lengths;
    const size_t begin = i;
    for (; i < n && level[i] == l; ++i)
      if (raw[i] > 0) lengths.push_back(raw[i]);
    double r = median(lengths);
    if (r <= 0) r = baseline::hex_spacing(surface_area, double(i));
    if (begin > 0) r = std::min(r, previous);
    previous = r;
    level_radius[size_t(l)] = float(r);
  }
  return level_radius;
}

}  // namespace

SimplificationResult build_simplification_hierarchy(const TriangleMesh& input,
                                                    const SimplificationParams& p) {
  validate(input, p);
  SurfaceMesh work = nondegenerate_working_mesh(input);
  SimplificationResult result;
  std::vector<uint32_t> degree;
  size_t referenced = count_referenced(work, degree);
  // Each round multiplies the faces by four; the cap only guards against absurd targets.
  constexpr size_t kMaxTriangles = size_t(1) << 27;
  while (referenced < size_t(p.target_points) && 4 * work.triangles.size() <= kMaxTriangles) {
    work = split_1_to_4(work);
    ++result.subdivision_rounds;
    referenced = count_referenced(work, degree);
  }
  result.working_vertices = int64_t(referenced);
  const std::vector<SurfacePoint> where = jitter_vertices(work, degree, p);

  OmMesh mesh;
  std::vector<uint32_t> om_to_work;
  build_om_mesh(input, work, degree, where, referenced, mesh, om_to_work);
  std::vector<uint32_t> order;  // OpenMesh vertex indices
  std::vector<double> raw_radius;
  result.collapses = decimate_order(mesh, order, raw_radius);
  const size_t n = std::min(order.size(), size_t(p.target_points));

  const std::vector<int32_t> level = baseline::halving_levels(n);
  double surface_area = 0;
  for (size_t t = 0; t < work.triangles.size(); ++t) surface_area += triangle_area(work, t);
  const std::vector<float> level_radius = level_radii(level, raw_radius, n, surface_area);

  PointHierarchy& h = result.points;
  h.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const SurfacePoint& sp = where[om_to_work[order[i]]];
    const Vec3 q = baseline::point_on_face(input, sp.face, sp.u, sp.v);
    h.position[i] = {float(q.x), float(q.y), float(q.z)};
    h.normal[i] = baseline::face_normal(input, sp.face);
    h.level[i] = level[i];
    h.radius[i] = level_radius[size_t(level[i])];
    h.face[i] = int32_t(sp.face);
    h.uv[i] = baseline::float_uv(sp.u, sp.v);
  }
  return result;
}

}  // namespace stipple
