// Hand-written SVG: two panels (smallest / largest angle per triangle), one filled step curve per
// mesh, y axis in percent of that mesh's triangles.
#include <snapmc/quality/histogram_svg.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace snapmc::quality {
namespace {

constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", x);
  return b;
}

std::string tick_label(double x) {
  char b[32];
  if (std::abs(x - std::round(x)) < 1e-9)
    std::snprintf(b, sizeof b, "%.0f", x);
  else
    std::snprintf(b, sizeof b, "%g", x);
  return b;
}

double nice_step(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

// Percent of the histogram's total in each bin.
std::vector<double> percent(const AngleHistogram& h) {
  const double tot = static_cast<double>(h.total());
  std::vector<double> p(h.counts.size(), 0.0);
  if (tot > 0)
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = 100.0 * static_cast<double>(h.counts[i]) / tot;
  return p;
}

void panel(std::string& s, double x0, double y0, double w, double h, double lo, double hi, const std::string& title,
           const std::string& xlabel, const std::vector<NamedHistograms>& meshes, bool use_min) {
  double ymax = 0;
  for (const auto& m : meshes) {
    const auto& hist = use_min ? m.min_angle : m.max_angle;
    auto p = percent(hist);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double a = static_cast<double>(i) * hist.bin_degrees;
      if (a + hist.bin_degrees > lo && a < hi) ymax = std::max(ymax, p[i]);
    }
  }
  if (ymax <= 0) ymax = 1;
  const double ystep = nice_step(ymax, 5);
  ymax = std::ceil(ymax / ystep) * ystep;
  auto X = [&](double a) { return x0 + (a - lo) / (hi - lo) * w; };
  auto Y = [&](double v) { return y0 + h - v / ymax * h; };

  s += "<text x=\"" + num(x0 + w / 2) + "\" y=\"" + num(y0 - 14) +
       "\" text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\">" + esc(title) + "</text>\n";
  // grid and y ticks
  for (double v = 0; v <= ymax + 1e-9; v += ystep) {
    s += "<line x1=\"" + num(x0) + "\" y1=\"" + num(Y(v)) + "\" x2=\"" + num(x0 + w) + "\" y2=\"" + num(Y(v)) +
         "\" stroke=\"#e0e0e0\"/>\n";
    s += "<text x=\"" + num(x0 - 6) + "\" y=\"" + num(Y(v) + 4) + "\" text-anchor=\"end\" font-size=\"12\">" +
         tick_label(v) + "</text>\n";
  }
  const double xstep = nice_step(hi - lo, 6);
  for (double a = lo; a <= hi + 1e-9; a += xstep) {
    s += "<line x1=\"" + num(X(a)) + "\" y1=\"" + num(y0 + h) + "\" x2=\"" + num(X(a)) + "\" y2=\"" + num(y0 + h + 5) +
         "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + num(X(a)) + "\" y=\"" + num(y0 + h + 19) + "\" text-anchor=\"middle\" font-size=\"12\">" +
         tick_label(a) + "</text>\n";
  }
  // curves
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const auto& hist = use_min ? meshes[k].min_angle : meshes[k].max_angle;
    const auto p = percent(hist);
    const char* col = kColours[k % 5];
    std::string path = "M " + num(X(lo)) + " " + num(Y(0));
    for (std::size_t i = 0; i < p.size(); ++i) {
      double a0 = static_cast<double>(i) * hist.bin_degrees, a1 = a0 + hist.bin_degrees;
      if (a1 <= lo || a0 >= hi) continue;
      a0 = std::max(a0, lo);
      a1 = std::min(a1, hi);
      path += " L " + num(X(a0)) + " " + num(Y(p[i])) + " L " + num(X(a1)) + " " + num(Y(p[i]));
    }
    path += " L " + num(X(hi)) + " " + num(Y(0)) + " Z";
    s += std::string("<path d=\"") + path + "\" fill=\"" + col + "\" fill-opacity=\"0.30\" stroke=\"" + col +
         "\" stroke-width=\"1.5\"/>\n";
  }
  // axes
  s += "<line x1=\"" + num(x0) + "\" y1=\"" + num(y0 + h) + "\" x2=\"" + num(x0 + w) + "\" y2=\"" + num(y0 + h) +
       "\" stroke=\"black\"/>\n";
  s += "<line x1=\"" + num(x0) + "\" y1=\"" + num(y0) + "\" x2=\"" + num(x0) + "\" y2=\"" + num(y0 + h) +
       "\" stroke=\"black\"/>\n";
  s += "<text x=\"" + num(x0 + w / 2) + "\" y=\"" + num(y0 + h + 40) + "\" text-anchor=\"middle\" font-size=\"14\">" +
       esc(xlabel) + "</text>\n";
  s += "<text transform=\"translate(" + num(x0 - 44) + "," + num(y0 + h / 2) +
       ") rotate(-90)\" text-anchor=\"middle\" font-size=\"14\">triangles (%)</text>\n";
}

}  // namespace

std::string angle_histogram_svg(const std::vector<NamedHistograms>& meshes) {
  const double W = 1000, H = 470;
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1000\" height=\"470\" viewBox=\"0 0 1000 470\" "
       "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + num(W) + "\" height=\"" + num(H) + "\" fill=\"white\"/>\n";
  panel(s, 80, 60, 380, 300, 0, 60, "Smallest angle per triangle", "min angle (degrees)", meshes, true);
  panel(s, 580, 60, 380, 300, 60, 180, "Largest angle per triangle", "max angle (degrees)", meshes, false);
  // legend
  double lx = 80;
  const double ly = 445;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const char* col = kColours[k % 5];
    s += "<rect x=\"" + num(lx) + "\" y=\"" + num(ly - 11) + "\" width=\"18\" height=\"12\" fill=\"" + col +
         "\" fill-opacity=\"0.30\" stroke=\"" + col + "\"/>\n";
    const std::string label = meshes[k].name + " (" + std::to_string(meshes[k].min_angle.total()) + " triangles)";
    s += "<text x=\"" + num(lx + 24) + "\" y=\"" + num(ly) + "\" font-size=\"14\">" + esc(label) + "</text>\n";
    lx += 24 + 8.0 * static_cast<double>(label.size()) + 30;
  }
  s += "</svg>\n";
  return s;
}

void write_angle_histogram_svg(const std::filesystem::path& path, const std::vector<NamedHistograms>& meshes) {
  const std::string doc = angle_histogram_svg(meshes);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write SVG file '" + path.string() + "'");
    f.write(doc.data(), static_cast<std::streamsize>(doc.size()));
    f.close();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write SVG file '" + path.string() + "'");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write SVG file '" + path.string() + "': rename failed");
  }
}

}  // namespace snapmc::quality
