// vsa_driver: times CGAL's Variational_shape_approximation (Surface_mesh_approximation package)
// stage by stage on one mesh and prints one JSON object on stdout.
//
// Written for the vsamesh side-by-side benchmark (bench/run.py); it only calls CGAL's public
// API (Debian's libcgal-dev, header-only). Stages, in the order CGAL's own
// approximate_triangle_mesh() runs them:
//   load      read a polygon soup (OBJ/OFF/PLY/STL), optional soup repair (merge duplicate
//             points, drop degenerate polygons — what vsamesh's loader does too), orient,
//             convert to a Surface_mesh
//   setup     build the metric (per-face normals/areas) and the approximation object
//   seeding   initialize_seeds (which runs `--relaxations` Lloyd iterations per batch)
//   iterate   run(1), `--iterations` times, each timed
//   meshing   extract_mesh (anchors, chords, discrete CDT, anchor optimization)
// The final error is CGAL's own (compute_total_error) and, for comparability with vsamesh,
// recomputed here from the final labels and proxies with the exact formulas: L2,1 is the same
// `|T| ‖n − N‖²`; for L2 CGAL integrates *unsigned* corner distances, which overestimates
// faces that cross their proxy plane, so `error_exact` uses the signed distances.
//
// Usage: vsa_driver MESH [-k K] [--metric l21|l2] [--seeding random|incremental|hierarchical]
//                        [--iterations N] [--relaxations R] [--seed S] [--subdivision-ratio D]
//                        [--no-repair] [--no-meshing] [-o OUT.off]

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_approximation/L21_metric_plane_proxy.h>
#include <CGAL/Surface_mesh_approximation/L2_metric_plane_proxy.h>
#include <CGAL/Variational_shape_approximation.h>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace PMP = CGAL::Polygon_mesh_processing;
namespace VSA = CGAL::Surface_mesh_approximation;

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using Mesh = CGAL::Surface_mesh<Point>;
using VertexPointMap = boost::property_map<Mesh, boost::vertex_point_t>::type;
using face_descriptor = boost::graph_traits<Mesh>::face_descriptor;

namespace {

struct Options {
  std::string mesh;
  std::size_t k = 200;
  std::string metric = "l21";
  std::string seeding = "hierarchical";
  std::size_t iterations = 20;
  std::size_t relaxations = 5;  // CGAL's default number_of_relaxations
  unsigned seed = 0;
  double subdivision_ratio = 5.0;  // CGAL's default
  bool repair = true;
  bool meshing = true;
  std::string output;
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // Linux reports KiB
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "vsa_driver: " << why << "\n"
            << "usage: vsa_driver MESH [-k K] [--metric l21|l2] [--seeding "
               "random|incremental|hierarchical] [--iterations N] [--relaxations R] [--seed S] "
               "[--subdivision-ratio D] [--no-repair] [--no-meshing] [-o OUT.off]\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage("missing value after " + a);
      return argv[++i];
    };
    try {
      if (a == "-k") o.k = std::stoul(value());
      else if (a == "--metric") o.metric = value();
      else if (a == "--seeding") o.seeding = value();
      else if (a == "--iterations") o.iterations = std::stoul(value());
      else if (a == "--relaxations") o.relaxations = std::stoul(value());
      else if (a == "--seed") o.seed = static_cast<unsigned>(std::stoul(value()));
      else if (a == "--subdivision-ratio") o.subdivision_ratio = std::stod(value());
      else if (a == "--no-repair") o.repair = false;
      else if (a == "--no-meshing") o.meshing = false;
      else if (a == "-o") o.output = value();
      else if (!a.empty() && a[0] == '-') usage("unknown option " + a);
      else if (o.mesh.empty()) o.mesh = a;
      else usage("more than one mesh given");
    } catch (const std::exception&) {
      usage("bad value for " + a);
    }
  }
  if (o.mesh.empty()) usage("no mesh given");
  if (o.metric != "l21" && o.metric != "l2") usage("metric must be l21 or l2");
  if (o.seeding != "random" && o.seeding != "incremental" && o.seeding != "hierarchical")
    usage("seeding must be random, incremental or hierarchical");
  if (o.k == 0) usage("k must be >= 1");
  return o;
}

std::string json_array(const std::vector<double>& v) {
  std::ostringstream s;
  s.precision(17);
  s << '[';
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
  s << ']';
  return s.str();
}

// Exact per-face errors from the final partition (see the header comment for why).
double exact_l21(const Mesh& m, const std::vector<std::size_t>& label,
                 const std::vector<Vector>& normals) {
  double total = 0.0;
  for (face_descriptor f : faces(m)) {
    auto h = halfedge(f, m);
    const Point& a = m.point(source(h, m));
    const Point& b = m.point(target(h, m));
    const Point& c = m.point(target(next(h, m), m));
    Vector av = CGAL::cross_product(b - a, c - a) / 2.0;
    double area = std::sqrt(av.squared_length());
    if (!(area > 0.0)) continue;
    Vector d = av / area - normals[label[f.idx()]];
    total += area * d.squared_length();
  }
  return total;
}

double exact_l2(const Mesh& m, const std::vector<std::size_t>& label,
                const std::vector<Kernel::Plane_3>& planes) {
  double total = 0.0;
  for (face_descriptor f : faces(m)) {
    auto h = halfedge(f, m);
    const Point& a = m.point(source(h, m));
    const Point& b = m.point(target(h, m));
    const Point& c = m.point(target(next(h, m), m));
    double area = std::sqrt(CGAL::squared_area(a, b, c));
    const Kernel::Plane_3& p = planes[label[f.idx()]];
    Vector n = p.orthogonal_vector();
    double len = std::sqrt(n.squared_length());
    if (!(len > 0.0)) continue;
    auto sd = [&](const Point& x) { return (p.a() * x.x() + p.b() * x.y() + p.c() * x.z() + p.d()) / len; };
    double d1 = sd(a), d2 = sd(b), d3 = sd(c);
    total += area / 6.0 * (d1 * d1 + d2 * d2 + d3 * d3 + d1 * d2 + d1 * d3 + d2 * d3);
  }
  return total;
}

template <typename Metric, typename ProxyT>
int run(const Options& o, Mesh& mesh, double load_s, std::size_t soup_faces) {
  VertexPointMap vpm = get(boost::vertex_point, const_cast<const Mesh&>(mesh));

  // setup: the metric precomputes per-face normals and areas
  auto t0 = Clock::now();
  Metric metric(mesh, vpm);
  CGAL::Variational_shape_approximation<Mesh, VertexPointMap, Metric> approx(mesh, vpm, metric);
  const double setup_s = seconds_since(t0);

  VSA::Seeding_method method = o.seeding == "random"        ? VSA::RANDOM
                               : o.seeding == "incremental" ? VSA::INCREMENTAL
                                                            : VSA::HIERARCHICAL;
  std::srand(o.seed);  // CGAL's random seeding draws from std::rand
  t0 = Clock::now();
  const std::size_t k = approx.initialize_seeds(CGAL::parameters::seeding_method(method)
                                                    .max_number_of_proxies(o.k)
                                                    .number_of_relaxations(o.relaxations));
  const double seeding_s = seconds_since(t0);
  const double seeding_error = approx.compute_total_error();

  std::vector<double> history, per_iteration;
  t0 = Clock::now();
  for (std::size_t i = 0; i < o.iterations; ++i) {
    auto ti = Clock::now();
    history.push_back(approx.run(1));
    per_iteration.push_back(seconds_since(ti));
  }
  const double iterations_s = seconds_since(t0);
  const double error = approx.compute_total_error();

  // labels and proxies, for the exact error
  double error_exact = 0.0;
  {
    auto fpm = mesh.add_property_map<face_descriptor, std::size_t>("f:vsa_driver_proxy", 0).first;
    std::vector<ProxyT> proxies;
    approx.output(CGAL::parameters::face_proxy_map(fpm).proxies(std::back_inserter(proxies)));
    std::vector<std::size_t> label(mesh.number_of_faces(), 0);
    for (face_descriptor f : faces(mesh)) label[f.idx()] = fpm[f];
    if constexpr (std::is_same_v<ProxyT, Vector>) error_exact = exact_l21(mesh, label, proxies);
    else error_exact = exact_l2(mesh, label, proxies);
    mesh.remove_property_map(fpm);
  }

  double meshing_s = 0.0;
  bool valid = false;
  std::size_t out_vertices = 0, out_faces = 0;
  if (o.meshing) {
    t0 = Clock::now();
    valid = approx.extract_mesh(CGAL::parameters::subdivision_ratio(o.subdivision_ratio));
    meshing_s = seconds_since(t0);
    std::vector<Point> anchors;
    std::vector<std::array<std::size_t, 3>> triangles;
    approx.output(CGAL::parameters::anchors(std::back_inserter(anchors))
                      .triangles(std::back_inserter(triangles)));
    out_vertices = anchors.size();
    out_faces = triangles.size();
    if (!o.output.empty()) {
      std::ofstream out(o.output);
      out.precision(17);
      out << "OFF\n" << anchors.size() << ' ' << triangles.size() << " 0\n";
      for (const Point& p : anchors) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      for (const auto& t : triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
      if (!out) {
        std::cerr << "vsa_driver: cannot write " << o.output << "\n";
        return 1;
      }
    }
  }

  const double nf = static_cast<double>(mesh.number_of_faces());
  const double per_iter_mean = o.iterations ? iterations_s / static_cast<double>(o.iterations) : 0.0;
  std::vector<double> sorted = per_iteration;
  std::sort(sorted.begin(), sorted.end());
  const double per_iter_median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];

  std::ostringstream j;
  j.precision(17);
  j << "{\"tool\":\"cgal\",\"cgal_version\":\"" << CGAL_STRINGIZE(CGAL_VERSION) << "\""
    << ",\"mesh\":\"" << o.mesh << "\""
    << ",\"soup_faces\":" << soup_faces << ",\"faces\":" << mesh.number_of_faces()
    << ",\"vertices\":" << mesh.number_of_vertices() << ",\"k\":" << o.k
    << ",\"proxies\":" << k << ",\"metric\":\"" << o.metric << "\""
    << ",\"seeding\":\"" << o.seeding << "\",\"relaxations\":" << o.relaxations
    << ",\"seed\":" << o.seed << ",\"iterations\":" << o.iterations
    << ",\"seeding_error\":" << seeding_error << ",\"error\":" << error
    << ",\"error_exact\":" << error_exact << ",\"history\":" << json_array(history)
    << ",\"iteration_s\":" << json_array(per_iteration)
    << ",\"timings\":{\"load_s\":" << load_s << ",\"setup_s\":" << setup_s
    << ",\"seeding_s\":" << seeding_s << ",\"iterations_s\":" << iterations_s
    << ",\"per_iteration_s\":" << per_iter_mean << ",\"per_iteration_median_s\":" << per_iter_median
    << ",\"meshing_s\":" << meshing_s
    << ",\"total_s\":" << (setup_s + seeding_s + iterations_s + meshing_s) << "}"
    << ",\"per_face\":{\"iteration_ns\":" << per_iter_mean / nf * 1e9
    << ",\"meshing_ns\":" << meshing_s / nf * 1e9 << "}"
    << ",\"output\":{\"vertices\":" << out_vertices << ",\"faces\":" << out_faces
    << ",\"valid\":" << (valid ? "true" : "false") << "}"
    << ",\"peak_rss_mb\":" << peak_rss_mb() << "}";
  std::cout << j.str() << std::endl;
  return 0;
}

// Reads, repairs and orients the soup, then converts it; the soup is freed on return so that it
// does not count in the peak memory of the stages that follow.
bool load(const Options& o, Mesh& mesh, std::size_t& soup_faces) {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(o.mesh, points, polygons) || polygons.empty()) return false;
  soup_faces = polygons.size();
  if (o.repair) PMP::repair_polygon_soup(points, polygons);
  PMP::orient_polygon_soup(points, polygons);
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);

  auto t0 = Clock::now();
  Mesh mesh;
  std::size_t soup_faces = 0;
  if (!load(o, mesh, soup_faces)) {
    std::cerr << "vsa_driver: cannot read " << o.mesh << "\n";
    return 1;
  }
  const double load_s = seconds_since(t0);
  if (num_faces(mesh) == 0 || !CGAL::is_triangle_mesh(mesh)) {
    std::cerr << "vsa_driver: " << o.mesh << " is not a non-empty triangle mesh\n";
    return 1;
  }

  if (o.metric == "l21")
    return run<VSA::L21_metric_plane_proxy<Mesh>, Vector>(o, mesh, load_s, soup_faces);
  return run<VSA::L2_metric_plane_proxy<Mesh>, Kernel::Plane_3>(o, mesh, load_s, soup_faces);
}
