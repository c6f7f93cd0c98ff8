// One test per figure (issue 18), reading back from the SVG what can be checked in it: the
// legend's box clear of the plotted lines, phase ticks at multiples of 90 degrees and no scaled
// "(x10^3)" axis, decade labels apart from each other and from the axis title, the shaded band
// of the notch depth and the zoom window that scales with it, the GM and PM labels apart, the
// time plot's zoom and error envelope, the PSD of e, and the symbols typeset (S_e, y_d,
// sigma_i as subscripts and Greek letters, not as "S_e" text).
//
// PLplot's svg driver (drivers/svg.c, PLplot 5.15) writes every line and filled polygon as a
// <polyline> with `stroke`, `fill` and `points` (device units, y up, inside one flipping <g>),
// and every text as <text font-size="F" transform="matrix(a b c d X Y)" text-anchor="...">,
// (X, Y) being the text's reference point in the same units: the geometry below reads those.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "util/test_util.h"

namespace flapkit_test {
namespace figures_svg_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

struct Box {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  void Add(double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  bool Intersects(const Box& o) const {
    return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  bool Contains(const Box& o) const {
    return o.x0 >= x0 - 0.5 && o.x1 <= x1 + 0.5 && o.y0 >= y0 - 0.5 && o.y1 <= y1 + 0.5;
  }
  double width() const { return x1 - x0; }
};

struct Poly {
  std::string stroke, fill;
  std::vector<std::pair<double, double>> points;
  Box box;
};

struct Text {
  std::string text;  // tags removed, character references decoded (SvgText)
  std::string raw;   // the element's inner markup (tspans kept)
  double x = 0, y = 0, size = 0;
  bool rotated = false;
  std::string anchor;
  // Its extent, estimated: 0.55 font sizes per character (DejaVu Sans averages 0.55-0.6).
  Box Extent() const {
    const double w = 0.55 * size * static_cast<double>(text.size());
    Box b;
    if (rotated) {
      b.Add(x - 0.5 * size, y - 0.5 * w);
      b.Add(x + 0.5 * size, y + 0.5 * w);
      return b;
    }
    const double left = anchor == "end" ? x - w : anchor == "middle" ? x - 0.5 * w : x;
    b.Add(left, y - 0.3 * size);
    b.Add(left + w, y + 0.7 * size);
    return b;
  }
};

bool IsWordChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// The value of the attribute `name` (the first `name="..."` starting at a word boundary, as the
// regex \bname="([^"]*)" finds it). Plain searches, not std::regex: libstdc++'s regex
// backtracks per character, and on plots' polylines of thousands of points it took 28 s of the
// sanitizer suite (docs/build.md).
std::string Attr(const std::string& element, const std::string& name) {
  const std::string key = name + "=\"";
  for (size_t at = element.find(key); at != std::string::npos; at = element.find(key, at + 1)) {
    if (at > 0 && IsWordChar(element[at - 1]) && IsWordChar(name.front())) continue;
    const size_t from = at + key.size(), to = element.find('"', from);
    if (to == std::string::npos) return std::string();
    return element.substr(from, to - from);
  }
  return std::string();
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<Poly> Polylines(const std::string& svg) {
  std::vector<Poly> out;
  for (size_t at = svg.find("<polyline"); at != std::string::npos;
       at = svg.find("<polyline", at + 1)) {
    const size_t end = svg.find("/>", at);
    if (end == std::string::npos) break;
    const std::string e = svg.substr(at, end - at);
    Poly p;
    p.stroke = Lower(Attr(e, "stroke"));
    p.fill = Lower(Attr(e, "fill"));
    const std::string pts = Attr(e, "points");
    const char* s = pts.c_str();
    char* next = nullptr;
    while (true) {
      const double x = std::strtod(s, &next);
      if (next == s) break;
      s = next;
      if (*s == ',') ++s;
      const double y = std::strtod(s, &next);
      if (next == s) break;
      s = next;
      p.points.push_back({x, y});
      p.box.Add(x, y);
    }
    out.push_back(p);
  }
  return out;
}

std::vector<Text> Texts(const std::string& svg) {
  std::vector<Text> out;
  // The matches of the regex <text([^>]*)>(.*?)</text> ('.' stops at a newline), by plain
  // searches (see Attr).
  size_t at = svg.find("<text");
  while (at != std::string::npos) {
    const size_t close = svg.find('>', at);
    const size_t stop = close == std::string::npos ? close : svg.find("</text>", close);
    if (stop == std::string::npos) break;
    if (svg.find('\n', close) < stop) {  // no match starts here
      at = svg.find("<text", at + 1);
      continue;
    }
    Text t;
    const std::string attrs = svg.substr(at + 5, close - at - 5);
    const std::string content = svg.substr(close + 1, stop - close - 1);
    at = svg.find("<text", stop + 7);
    double m[6] = {0, 0, 0, 0, 0, 0};
    const std::string mat = Attr(attrs, "transform");
    const size_t open = mat.find('(');
    if (open != std::string::npos) {
      const char* s = mat.c_str() + open + 1;
      char* next = nullptr;
      for (double& v : m) {
        v = std::strtod(s, &next);
        s = next;
      }
    }
    t.x = m[4];
    t.y = m[5];
    t.rotated = std::abs(m[1]) > 0.5;
    t.size = std::atof(Attr(attrs, "font-size").c_str());
    t.anchor = Attr(attrs, "text-anchor");
    t.raw = content;
    t.text = SvgText("<text>" + t.raw + "</text>");
    out.push_back(t);
  }
  return out;
}

bool IsNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// The legends' boxes: closed black outlines of 5 points (plot.cc draws each legend's box so)
// narrower than the frame of the plot.
std::vector<Box> LegendBoxes(const std::vector<Poly>& polys, const Box& page) {
  std::vector<Box> out;
  for (const Poly& p : polys) {
    if (p.stroke == "#000000" && p.fill == "none" && p.points.size() == 5 &&
        p.points.front() == p.points.back() && p.box.width() < 0.45 * page.width() &&
        p.box.x0 > page.x0 + 0.5 * page.width()) {
      out.push_back(p.box);
    }
  }
  return out;
}

Box Page(const std::vector<Poly>& polys) {
  Box b;
  for (const Poly& p : polys) {
    b.Add(p.box.x0, p.box.y0);
    b.Add(p.box.x1, p.box.y1);
  }
  return b;
}

// The legend entries `labels` (as SvgText reads them) are drawn inside a legend box, and every
// line drawn in one of `colors` that is not inside a legend box (its line samples) stays clear
// of every legend box.
void ExpectLegendsClearOfData(const std::string& svg, const std::vector<std::string>& colors,
                              const std::vector<std::string>& labels) {
  const std::vector<Poly> polys = Polylines(svg);
  ASSERT_FALSE(polys.empty());
  const std::vector<Box> legends = LegendBoxes(polys, Page(polys));
  ASSERT_FALSE(legends.empty()) << "no legend box found";
  const std::vector<Text> texts = Texts(svg);
  for (const std::string& label : labels) {
    bool found = false, inside = false;
    for (const Text& t : texts) {
      if (t.text != label) continue;
      found = true;
      for (const Box& l : legends) {
        inside = inside || (t.x > l.x0 && t.x < l.x1 && t.y > l.y0 && t.y < l.y1);
      }
    }
    EXPECT_TRUE(found) << "legend entry '" << label << "' not drawn";
    EXPECT_TRUE(inside) << "legend entry '" << label << "' outside the legend's box";
  }
  int data_lines = 0;
  for (const Poly& p : polys) {
    if (std::find(colors.begin(), colors.end(), p.stroke) == colors.end()) continue;
    bool sample = false;
    for (const Box& l : legends) sample = sample || l.Contains(p.box);
    if (sample) continue;
    ++data_lines;
    for (const Box& l : legends) {
      EXPECT_FALSE(l.Intersects(p.box))
          << "a data line (" << p.stroke << ", " << p.points.size() << " points, x " << p.box.x0
          << ".." << p.box.x1 << ", y " << p.box.y0 << ".." << p.box.y1
          << ") reaches into the legend (x " << l.x0 << ".." << l.x1 << ", y " << l.y0 << ".."
          << l.y1 << ")";
    }
  }
  if (!colors.empty()) {
    EXPECT_GT(data_lines, 0);
  }
}

// The numeric y-axis labels left of the frame whose reference points lie in [y_lo, y_hi].
std::vector<double> AxisNumbers(const std::vector<Text>& texts, double x_max, double y_lo,
                                double y_hi) {
  std::vector<double> out;
  for (const Text& t : texts) {
    double v = 0;
    if (!t.rotated && t.x < x_max && t.y >= y_lo && t.y <= y_hi && IsNumber(t.text, &v)) {
      out.push_back(v);
    }
  }
  return out;
}

void ExpectNoScaledAxis(const std::string& svg) {
  const std::string text = SvgText(svg);
  EXPECT_EQ(text.find("(x10"), std::string::npos) << "a scaled axis label";
}

void ExpectSymbolsTypeset(const std::string& svg) {
  const std::string text = SvgText(svg);
  for (const char* raw : {"S_e", "y_d", "sigma_i", "alpha_i", "beta_i"}) {
    EXPECT_EQ(text.find(raw), std::string::npos) << raw << " written as plain text";
  }
}

std::string Plant() { return SourcePath("data/reference/appendix_plant_4th_order.json"); }

class FiguresSvgTest : public ::testing::Test {
 protected:
  std::string Svg(const std::string& args, const std::string& file) {
    const CommandResult r = RunFlapkit(args);
    EXPECT_EQ(r.exit_code, 0) << Show(r);
    return ReadBytes(dir_.File(file));
  }
  TempDir dir_;
};

TEST_F(FiguresSvgTest, BodeLegendClearOfTheCurvesAndPhaseTicksAtMultiplesOf90) {
  const std::string svg =
      Svg("bode " + Quote(Plant()) + " --plot " + Quote(dir_.File("bode.svg")) + " --overlay " +
              Quote(SourcePath("data/truth_plant.json")) + " --json",
          "bode.svg");
  ASSERT_FALSE(svg.empty());
  ExpectLegendsClearOfData(svg, {"#0072b2", "#d55e00"},
                           {"appendix_plant_4th_order.json (4 states)", "truth_plant.json (12 states)"});
  ExpectNoScaledAxis(svg);
  const std::vector<Poly> polys = Polylines(svg);
  const Box page = Page(polys);
  // The phase panel is the lower half of the page (y up); its labels sit left of the frame.
  const std::vector<double> phase =
      AxisNumbers(Texts(svg), page.x0 + 0.09 * page.width(), page.y0, 0.5 * (page.y0 + page.y1));
  ASSERT_GE(phase.size(), 3u);
  for (double v : phase) EXPECT_EQ(std::fmod(v, 90.0), 0.0) << v;
}

// A diagonal model whose Hankel singular values span 15 decades: sigma_i = |b_i c_i| / (1 -
// a^2) for distinct-enough modes, c_i = 10^-i (14 decades below sigma_1), and the truth plant
// (5 decades): either way the decade labels must not collide.
std::string WideHsvModel(const TempDir& dir) {
  nlohmann::json A = nlohmann::json::array(), B = nlohmann::json::array(), C = nlohmann::json::array();
  const int n = 15;
  for (int i = 0; i < n; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < n; ++j) row.push_back(i == j ? 0.3 + 0.04 * i : 0.0);
    A.push_back(row);
    B.push_back({1.0});
    C.push_back(std::pow(10.0, -i));
  }
  const nlohmann::json m = {{"format", "flapkit.statespace/1"}, {"sample_rate_hz", 1000.0},
                            {"A", A}, {"B", B}, {"C", {C}}, {"D", {{0.0}}}};
  WriteText(dir.File("wide.json"), m.dump());
  return dir.File("wide.json");
}

TEST_F(FiguresSvgTest, HankelDecadeLabelsApartFromEachOtherAndTheAxisTitle) {
  for (const std::string& model : {SourcePath("data/truth_plant.json"), WideHsvModel(dir_)}) {
    SCOPED_TRACE(model);
    const std::string svg =
        Svg("reduce " + Quote(model) + " --order 4 -o " + Quote(dir_.File("r.json")) + " --plot " +
                Quote(dir_.File("hsv.svg")) + " --json",
            "hsv.svg");
    ASSERT_FALSE(svg.empty());
    ExpectSymbolsTypeset(svg);
    ExpectLegendsClearOfData(svg, {}, {"kept (4)"});
    const std::vector<Text> texts = Texts(svg);
    std::vector<const Text*> decades;
    const Text* title = nullptr;
    for (const Text& t : texts) {
      if (t.rotated && t.text.find("Hankel singular value") != std::string::npos) title = &t;
      if (!t.rotated && t.raw.find("tspan") != std::string::npos && t.text.rfind("10", 0) == 0) {
        decades.push_back(&t);
      }
    }
    ASSERT_NE(title, nullptr);
    ASSERT_GE(decades.size(), 2u);
    EXPECT_LE(decades.size(), 7u) << "more decade labels than a panel holds";
    std::sort(decades.begin(), decades.end(),
              [](const Text* a, const Text* b) { return a->y < b->y; });
    for (size_t k = 0; k + 1 < decades.size(); ++k) {
      EXPECT_FALSE(decades[k]->Extent().Intersects(decades[k + 1]->Extent()))
          << decades[k]->text << " and " << decades[k + 1]->text << " collide";
    }
    for (const Text* d : decades) {
      EXPECT_FALSE(d->Extent().Intersects(title->Extent())) << d->text << " touches the title";
    }
  }
}

TEST_F(FiguresSvgTest, AnalyzeNotchBandShadedWindowScalesAndLoopPhaseTicksAt90) {
  const std::string prefix = dir_.File("a_");
  for (const char* band : {"0.5", "0.1"}) {
    SCOPED_TRACE(band);
    const CommandResult r =
        RunFlapkit("analyze --plant " + Quote(Plant()) + " --afc " +
                   Quote(SourcePath("data/afc/case3_hrs.json")) + " --band-hz " + band +
                   " --plot-prefix " + Quote(prefix) + " --json");
    ASSERT_EQ(r.exit_code, 0) << Show(r);
    const std::string se = ReadBytes(prefix + "sensitivity.svg");
    ExpectSymbolsTypeset(se);
    ExpectLegendsClearOfData(se, {"#0072b2", "#d55e00"}, {"|Se|", "|Q|"});
    // The band of the notch depth is shaded: one polygon in the band tint, 1/6 of the zoom's
    // window wide (the window is 6 half-widths either side), whatever the band.
    const std::vector<Poly> polys = Polylines(se);
    const Poly* shade = nullptr;
    for (const Poly& p : polys) {
      if (p.fill == "#d6e8f6") shade = &p;
    }
    ASSERT_NE(shade, nullptr) << "no shaded band";
    // The zoom's frame: the widest black line in the lower half.
    const Box page = Page(polys);
    double frame = 0;
    for (const Poly& p : polys) {
      if (p.stroke == "#000000" && p.box.y1 < 0.5 * (page.y0 + page.y1)) {
        frame = std::max(frame, p.box.width());
      }
    }
    ASSERT_GT(frame, 0);
    EXPECT_NEAR(shade->box.width() / frame, 1.0 / 6.0, 0.01);
    EXPECT_TRUE(SvgHasText(se, std::string("+-") + band + " Hz"));

    const std::string loop = ReadBytes(prefix + "loop.svg");
    ExpectNoScaledAxis(loop);
    const std::vector<Text> texts = Texts(loop);
    const Box lpage = Page(Polylines(loop));
    const std::vector<double> phase = AxisNumbers(texts, lpage.x0 + 0.09 * lpage.width(),
                                                  lpage.y0, 0.5 * (lpage.y0 + lpage.y1));
    ASSERT_GE(phase.size(), 3u);
    for (double v : phase) EXPECT_EQ(std::fmod(v, 90.0), 0.0) << v;
    // The GM and PM labels do not overprint each other or any other text.
    for (const Text& t : texts) {
      if (t.text.rfind("GM ", 0) != 0 && t.text.rfind("PM ", 0) != 0) continue;
      for (const Text& o : texts) {
        if (&o == &t || o.text.empty() || o.text.size() == 1) continue;  // marker glyphs
        EXPECT_FALSE(t.Extent().Intersects(o.Extent()))
            << "'" << t.text << "' overprints '" << o.text << "'";
      }
    }
  }
}

TEST_F(FiguresSvgTest, SimulateTimeZoomErrorEnvelopeAndPsdOfTheError) {
  const std::string prefix = dir_.File("s_");
  const CommandResult r =
      RunFlapkit("simulate --plant " + Quote(Plant()) + " --afc " +
                 Quote(SourcePath("data/afc/case2_afc.json")) + " --seconds 2 --plot-prefix " +
                 Quote(prefix) + " --json");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const std::string time = ReadBytes(prefix + "time.svg");
  ExpectSymbolsTypeset(time);
  ExpectLegendsClearOfData(time, {"#0072b2"}, {"y (output)", "yd (reference)"});
  EXPECT_TRUE(SvgHasText(time, "The last 5 reference cycles"));
  EXPECT_TRUE(SvgHasText(time, "envelope"));
  // The envelope is on a log axis: decade labels (10 with a superscript).
  int decades = 0;
  for (const Text& t : Texts(time)) {
    decades += t.raw.find("tspan") != std::string::npos && t.text.rfind("10", 0) == 0 ? 1 : 0;
  }
  EXPECT_GE(decades, 2);
  const std::string psd = ReadBytes(prefix + "psd.svg");
  ExpectSymbolsTypeset(psd);
  EXPECT_TRUE(SvgHasText(psd, "PSD of the error e"));
  ExpectLegendsClearOfData(psd, {"#0072b2", "#d55e00"},
                           {"with controller", "without controller"});
  // No harmonic label inside the legend.
  const std::vector<Box> legends = LegendBoxes(Polylines(psd), Page(Polylines(psd)));
  ASSERT_FALSE(legends.empty());
  for (const Text& t : Texts(psd)) {
    if (t.text.find("Hz") == std::string::npos || t.text.find("frequency") != std::string::npos) {
      continue;
    }
    Box at;
    at.Add(t.x, t.y);
    at.Add(t.x + 1, t.y + 1);
    for (const Box& l : legends) EXPECT_FALSE(l.Intersects(at)) << t.text << " in the legend";
  }
  const std::string params = ReadBytes(prefix + "params.svg");
  ExpectSymbolsTypeset(params);
}

}  // namespace
}  // namespace figures_svg_test
}  // namespace flapkit_test
