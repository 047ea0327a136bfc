// `slidelink figures` end to end (issue 16): every figure of the paper's
// section 4 written, each curve figure's pixels where its CSV says, the
// differences in the index recomputed from the CSV, the index referencing
// every file.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "helpers.hpp"
#include "render/plot.hpp"
#include "render/png_io.hpp"
#include "render/scene.hpp"

using namespace slidelink;
using namespace slidelink::render;
using namespace slidelink::render::test;
using nlohmann::json;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// CSV of numbers with a header: columns by name.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  const std::vector<double>& col(const std::string& n) const {
    const auto it = std::find(names.begin(), names.end(), n);
    REQUIRE_MESSAGE(it != names.end(), "no column " << n);
    return cols[static_cast<std::size_t>(it - names.begin())];
  }
};
Table read_csv(const std::filesystem::path& p) {
  std::ifstream f(p);
  Table t;
  std::string line, cell;
  std::getline(f, line);
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) t.names.push_back(cell);
  t.cols.resize(t.names.size());
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    for (std::size_t c = 0; std::getline(ls, cell, ','); ++c) t.cols.at(c).push_back(std::stod(cell));
  }
  return t;
}

struct Px {
  double x, y;
};
double seg_dist(Px p, Px a, Px b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  const double u = l2 > 0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(p.x - a.x - u * dx, p.y - a.y - u * dy);
}
// Distance from p to the polyline `c` near sample j (the curves share sample times).
double dist_near(const std::vector<Px>& c, std::size_t j, Px p, std::size_t window = 6) {
  double d = 1e300;
  const std::size_t lo = j > window ? j - window : 0, hi = std::min(c.size() - 1, j + window);
  for (std::size_t i = lo; i < hi; ++i) d = std::min(d, seg_dist(p, c[i], c[i + 1]));
  return d;
}

// The figures of one run of the command, made once for all test cases.
struct Output {
  TempDir dir{"figures"};
  int rc = -1;
  json manifest;
  std::string index;
  Output() {
    // Under the sanitizers every kind of figure once (the whole set runs in the
    // optimised build: the spectral references take 20x longer there).
#ifdef SLIDELINK_SANITIZE_BUILD
    const std::string only = " --only 2,3,4,6,9";
#else
    const std::string only;
#endif
    const std::string cmd = std::string("'") + SLIDELINK_BINARY + "' figures -q --out '" + dir.path.string() +
                            "' --cases '" + SLIDELINK_SOURCE_DIR + "/cases'" + only + " 2>'" +
                            (dir.path / "stderr.txt").string() + "'";
    rc = std::system(cmd.c_str());
    if (rc == 0) manifest = json::parse(slurp(dir.path / "figures.json"));
    index = slurp(dir.path / "index.html");
  }
};
Output& output() {
  static Output o;
  return o;
}

std::set<int> expected_figures() {
#ifdef SLIDELINK_SANITIZE_BUILD
  return {2, 3, 4, 6, 9};
#else
  return {2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14};
#endif
}

}  // namespace

TEST_SUITE("figures") {
  TEST_CASE("figures writes every figure of section 4, and the index references every file") {
    Output& o = output();
    REQUIRE_MESSAGE(o.rc == 0, slurp(o.dir.path / "stderr.txt"));
    CHECK(slurp(o.dir.path / "stderr.txt").empty());  // -q: nothing on stderr
    std::set<int> numbers;
    for (const json& f : o.manifest["figures"]) {
      const int n = f["number"];
      numbers.insert(n);
      const std::string png = f["png"];
      INFO("figure " << n);
      const Image img = read_png((o.dir.path / png).string());
      CHECK(img.width >= 900);
      CHECK(o.index.find("src=\"" + png + "\"") != std::string::npos);
      CHECK(o.index.find("<h2>Figure " + std::to_string(n) + "</h2>") != std::string::npos);
      // The caption from the paper, not mangled.
      const std::string cap = f["caption"];
      CHECK(cap.size() > 10);
      CHECK(o.index.find(cap.substr(0, 20)) != std::string::npos);
      for (const std::string c : f["cases"]) {
        CHECK(std::filesystem::is_regular_file(o.dir.path / c));
        CHECK(o.index.find("href=\"" + c + "\"") != std::string::npos);
        // The copy is the case file itself.
        CHECK(slurp(o.dir.path / c) == slurp(std::filesystem::path(SLIDELINK_SOURCE_DIR) / c));
      }
      if (f.contains("csv")) {
        CHECK(std::filesystem::is_regular_file(o.dir.path / f["csv"].get<std::string>()));
        CHECK(o.index.find("href=\"" + f["csv"].get<std::string>() + "\"") != std::string::npos);
      }
    }
    CHECK(numbers == expected_figures());
    // Nothing else in the folder but what the index names (and stderr.txt of this test).
    for (const auto& e : std::filesystem::directory_iterator(o.dir.path)) {
      const std::string name = e.path().filename().string();
      if (name == "stderr.txt" || name == "index.html" || name == "figures.json" || name == "cases") continue;
      CHECK_MESSAGE(o.index.find("\"" + name + "\"") != std::string::npos, name);
    }
  }

  TEST_CASE("each curve figure's pixels lie where its CSV says") {
    Output& o = output();
    REQUIRE(o.rc == 0);
    int curve_figures = 0;
    for (const json& f : o.manifest["figures"]) {
      if (!f.contains("csv")) continue;
      ++curve_figures;
      const int n = f["number"];
      INFO("figure " << n);
      const Image img = read_png((o.dir.path / f["png"].get<std::string>()).string());
      const Table t = read_csv(o.dir.path / f["csv"].get<std::string>());
      const json& a = f["axes"];
      PlotAxes ax;
      ax.x0 = a["x0"], ax.x1 = a["x1"], ax.y0 = a["y0"], ax.y1 = a["y1"];
      ax.left = a["left"], ax.right = a["right"], ax.top = a["top"], ax.bottom = a["bottom"];
      // The axes span the data: time from 0 to the end, every curve inside.
      const std::vector<double>& time = t.col("t");
      CHECK(ax.x0 == doctest::Approx(time.front()));
      CHECK(ax.x1 == doctest::Approx(time.back()));
      // The axes box is drawn where the manifest says: dark ink along its left and bottom edges.
      auto dark = [&](double x, double y) {
        int best = 255;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) best = std::min<int>(best, img.at(static_cast<int>(x) + dx, static_cast<int>(y) + dy).g);
        return best < 110;
      };
      int ink = 0, probes = 0;
      for (double y = ax.top + 5; y < ax.bottom - 5; y += 7) ++probes, ink += dark(ax.left, y);
      for (double x = ax.left + 5; x < ax.right - 5; x += 7) ++probes, ink += dark(x, ax.bottom);
      CHECK(ink == probes);

      const json& series = f["series"];
      std::vector<std::vector<Px>> curves;
      std::vector<Rgba> colours;
      std::vector<double> widths;
      for (const json& s : series) {
        const std::vector<double>& y = t.col(s["column"]);
        CHECK(*std::min_element(y.begin(), y.end()) >= ax.y0);
        CHECK(*std::max_element(y.begin(), y.end()) <= ax.y1);
        std::vector<Px> c;
        for (std::size_t j = 0; j < y.size(); ++j) c.push_back({ax.px(time[j]), ax.py(y[j])});
        curves.push_back(std::move(c));
        colours.push_back(Rgba{s["colour"][0], s["colour"][1], s["colour"][2], 255});
        widths.push_back(s["width"]);
      }
      const json& lg = a["legend"];
      auto testable = [&](Px p) {
        const bool in_legend = p.x > lg[0].get<double>() - 4 && p.x < lg[2].get<double>() + 4 &&
                               p.y > lg[1].get<double>() - 4 && p.y < lg[3].get<double>() + 4;
        const double edge = 10;  // ticks and the frame
        return !in_legend && p.x > ax.left + edge && p.x < ax.right - edge && p.y > ax.top + edge &&
               p.y < ax.bottom - edge;
      };
      for (std::size_t i = 0; i < curves.size(); ++i) {
        INFO("series " << series[i]["label"].get<std::string>());
        const int r = widths[i] >= 3 ? 2 : 1;  // a wide line shows beside the thin ones drawn over it
        int found = 0, covered = 0, missing = 0, absent_checks = 0, stray = 0;
        for (std::size_t j = 0; j < curves[i].size(); j += 3) {
          const Px p = curves[i][j];
          if (!testable(p)) continue;
          if (nearest_colour2(img, p.x, p.y, colours[i], r) < 40 * 40) {
            ++found;
          } else {
            // Under a curve drawn later?
            bool under = false;
            for (std::size_t k = i + 1; k < curves.size(); ++k)
              under = under || dist_near(curves[k], j, p) < 0.5 * widths[k] + 2.0;
            (under ? covered : missing)++;
          }
          // And not where no curve is: 14 px above and below.
          for (double off : {-14.0, 14.0}) {
            const Px q{p.x, p.y + off};
            if (!testable(q)) continue;
            bool near_any = false;
            for (std::size_t k = 0; k < curves.size(); ++k)
              near_any = near_any || dist_near(curves[k], j, q, 12) < 0.5 * widths[k] + 5.0;
            if (near_any) continue;
            ++absent_checks;
            stray += nearest_colour2(img, q.x, q.y, colours[i], 1) < 60 * 60;
          }
        }
        CHECK(missing == 0);
        CHECK(found > 25);  // enough of every curve is visible and checked
        CHECK(found > (found + covered) / 4);
        CHECK(absent_checks > 20);
        CHECK(stray == 0);
      }
    }
    const std::set<int> all = expected_figures();
    CHECK(curve_figures ==
          static_cast<int>(std::count_if(all.begin(), all.end(), [](int n) { return n >= 4 && n != 9 && n != 12; })));
  }

  TEST_CASE("the differences in the index are the curves' (RMS and max, of peak)") {
    Output& o = output();
    REQUIRE(o.rc == 0);
    for (const json& f : o.manifest["figures"]) {
      if (!f.contains("csv")) continue;
      INFO("figure " << f["number"].get<int>());
      const Table t = read_csv(o.dir.path / f["csv"].get<std::string>());
      REQUIRE(f["differences"].size() == 3);
      for (const json& d : f["differences"]) {
        const std::vector<double>&a = t.col(d["series"]), &b = t.col(d["against"]);
        double peak = 0, mx = 0, ss = 0;
        for (std::size_t j = 0; j < a.size(); ++j) {
          peak = std::max(peak, std::abs(b[j]));
          mx = std::max(mx, std::abs(a[j] - b[j]));
          ss += (a[j] - b[j]) * (a[j] - b[j]);
        }
        const double rms = std::sqrt(ss / static_cast<double>(a.size()));
        // The CSV carries 10 digits: the same numbers to ~1e-8.
        CHECK(d["max_of_peak"].get<double>() == doctest::Approx(mx / peak).epsilon(1e-6));
        CHECK(d["rms_of_peak"].get<double>() == doctest::Approx(rms / peak).epsilon(1e-6));
        char b1[32], b2[32];
        std::snprintf(b1, sizeof b1, "%.2e", rms / peak);
        std::snprintf(b2, sizeof b2, "%.2e", mx / peak);
        CHECK(o.index.find(std::string(b1) + "</td><td class=\"n\">" + b2) != std::string::npos);
      }
    }
  }

  TEST_CASE("what the figures show: n = 4 near the reference, the end mass lowers the frequency") {
    Output& o = output();
    REQUIRE(o.rc == 0);
    for (const json& f : o.manifest["figures"]) {
      if (!f.contains("csv")) continue;
      const int n = f["number"];
      INFO("figure " << n);
      const Table t = read_csv(o.dir.path / f["csv"].get<std::string>());
      if (t.names.size() == 4) {  // reference, paper, consistent
        const json& d = f["differences"];
        // The consistent model at n = 4 against this reference is what `converge --reference spectral`
        // measured against 40 modes at rtol 1e-9 with the FE levels at dt 2.5e-5 s (docs/spectral.md,
        // RMS of peak at n = 4): an independent check of both the curve and the reference.
        const std::map<int, double> converge_n4 = {{4, 1.61e-2}, {5, 8.43e-3}, {7, 1.36e-2}, {8, 3.22e-3}};
        CHECK(d[1]["series"] == "consistent_n4");
        CHECK(d[1]["rms_of_peak"].get<double>() == doctest::Approx(converge_n4.at(n)).epsilon(0.03));
        // The paper formulation: its mesh error alone while the hub stands still (a few % of peak);
        // far off once the hub turns while the beam slides (docs/model.md section 5: its convective
        // forcing is of the size of the Coriolis term).
        CHECK(d[0]["series"] == "paper_n4");
        if (n == 4 || n == 5) CHECK(d[0]["rms_of_peak"].get<double>() < 0.03);
        else CHECK(d[0]["rms_of_peak"].get<double>() > 0.1);
      } else if (n == 6) {
        // Paper: "the end mass reduces the frequency of oscillation": mean period from zero crossings.
        auto period = [&](const std::vector<double>& y) {
          std::vector<double> z;
          for (std::size_t j = 1; j < y.size(); ++j)
            if ((y[j - 1] < 0) != (y[j] < 0)) z.push_back(t.col("t")[j]);
          REQUIRE(z.size() >= 3);
          return 2.0 * (z.back() - z.front()) / static_cast<double>(z.size() - 1);
        };
        for (const char* form : {"paper", "consistent"}) {
          const double p0 = period(t.col(std::string(form) + "_no_end_mass"));
          const double p1 = period(t.col(std::string(form) + "_end_mass"));
          CHECK(p1 > 1.2 * p0);
        }
      }
    }
  }

  TEST_CASE("figures: bad input exits 2 naming it, before anything is written") {
    TempDir d("figures_bad");
    struct Bad {
      const char* args;
      const char* message;
    };
    for (const Bad& b : {Bad{"--only 15", "--only: no figure '15'"}, Bad{"--only 4,x", "--only: no figure 'x'"},
                         Bad{"--modes 2", "--modes"}, Bad{"--jobs -1", "--jobs"},
                         Bad{"--cases /nonexistent", "/nonexistent/"}}) {
      INFO(b.args);
      const std::filesystem::path out = d.path / "out", err = d.path / "err.txt";
      const std::string cmd = std::string("'") + SLIDELINK_BINARY + "' figures " + b.args + " --out '" + out.string() +
                              "' 2>'" + err.string() + "'";
      const int rc = std::system(cmd.c_str());
      CHECK(WIFEXITED(rc));
      CHECK(WEXITSTATUS(rc) == 2);
      CHECK(slurp(err).find(b.message) != std::string::npos);
      CHECK_FALSE(std::filesystem::exists(out));
    }
  }

  TEST_CASE("pictures: the scene renderer's beam, the tip path, the transition element in every strip") {
    Output& o = output();
    REQUIRE(o.rc == 0);
    auto count = [](const Image& img, Rgba c, int x0, int y0, int x1, int y1) {
      long k = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) k += colour_distance2(img.at(x, y), c) < 30 * 30;
      return k;
    };
    for (const json& f : o.manifest["figures"]) {
      const int n = f["number"];
      if (f.contains("csv")) continue;
      INFO("figure " << n);
      const Image img = read_png((o.dir.path / f["png"].get<std::string>()).string());
      if (n == 3) {
        // Six strips of 150 px, 3 px apart: the beam in each, and the transition element in each.
        REQUIRE(img.height == 6 * 150 + 7 * 3);
        for (int s = 0; s < 6; ++s) {
          const int y0 = 3 + s * 153;
          INFO("strip " << s);
          CHECK(count(img, palette::free_a, 0, y0, img.width, y0 + 150) +
                    count(img, palette::free_b, 0, y0, img.width, y0 + 150) > 100);
          CHECK(count(img, palette::transition, 0, y0, img.width, y0 + 150) > 20);
        }
      } else {
        CHECK(img.width == 960);
        CHECK(img.height == 540);
        CHECK(count(img, palette::free_a, 0, 0, img.width, img.height) > 300);
        // The tip's path, drawn translucent over the background.
        const double al = palette::trace_alpha / 255.0;
        auto mix = [&](std::uint8_t c, std::uint8_t b) { return static_cast<std::uint8_t>(std::lround(al * c + (1 - al) * b)); };
        const Rgba path{mix(palette::trace.r, palette::background.r), mix(palette::trace.g, palette::background.g),
                        mix(palette::trace.b, palette::background.b), 255};
        if (n != 2) CHECK(count(img, path, 0, 0, img.width, img.height) > 100);
      }
    }
  }
}
