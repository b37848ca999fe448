#include "ipt/model/model_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ipt::model {

namespace {

double sample_value(const physics::SweepPlane& p, SignalKind kind, std::size_t i) {
  return kind == SignalKind::kInputCurrent ? p.input_current_a[i] : p.rectified_voltage_v[i];
}

// Display unit: mA for current (like the paper's tables), V for voltage.
double display_scale(SignalKind kind) { return kind == SignalKind::kInputCurrent ? 1e3 : 1.0; }
const char* display_unit(SignalKind kind) { return kind == SignalKind::kInputCurrent ? "mA" : "V"; }
const char* display_name(SignalKind kind) {
  return kind == SignalKind::kInputCurrent ? "Transmitter current I_in" : "Receiver voltage V_Rout";
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Three significant digits, like the paper's tables.
std::string sig3(double v) {
  if (v == 0.0) return "0";
  const int mag = static_cast<int>(std::floor(std::log10(std::abs(v))));
  const int decimals = std::max(0, 2 - mag);
  char f[16];
  std::snprintf(f, sizeof f, "%%.%df", decimals);
  return fmt(f, v);
}

double nice_ceiling(double v) {
  if (!(v > 0.0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0}) {
    if (m * p >= v) return m * p;
  }
  return 10.0 * p;
}

// A tick count in 4..6 that makes the step a round number (1, 2, 2.5 or 5 times a power of 10).
int nice_ticks(double range) {
  for (int n : {5, 4, 6}) {
    const double step = range / n;
    const double p = std::pow(10.0, std::floor(std::log10(step)));
    const double m = step / p;
    for (double ok : {1.0, 2.0, 2.5, 5.0, 10.0}) {
      if (std::abs(m - ok) < 1e-9) return n;
    }
  }
  return 5;
}

const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

class Svg {
 public:
  Svg(double w, double h) : w_(w), h_(h) {}
  void line(double x1, double y1, double x2, double y2, const std::string& style) {
    out_ << "<line x1=\"" << x1 << "\" y1=\"" << y1 << "\" x2=\"" << x2 << "\" y2=\"" << y2
         << "\" style=\"" << style << "\"/>\n";
  }
  void text(double x, double y, const std::string& s, const std::string& extra = "") {
    out_ << "<text x=\"" << x << "\" y=\"" << y << "\" " << extra << ">" << s << "</text>\n";
  }
  void polyline(const std::vector<std::pair<double, double>>& pts, const std::string& style) {
    out_ << "<polyline fill=\"none\" style=\"" << style << "\" points=\"";
    for (const auto& [x, y] : pts) out_ << fmt("%.1f", x) << "," << fmt("%.1f", y) << " ";
    out_ << "\"/>\n";
  }
  void circle(double x, double y, double r, const std::string& fill) {
    out_ << "<circle cx=\"" << fmt("%.1f", x) << "\" cy=\"" << fmt("%.1f", y) << "\" r=\"" << r
         << "\" fill=\"" << fill << "\"/>\n";
  }
  void rect(double x, double y, double w, double h, const std::string& style) {
    out_ << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << h
         << "\" style=\"" << style << "\"/>\n";
  }
  void save(const std::string& path) const {
    std::ofstream f(path);
    if (!f) throw std::runtime_error("cannot write plot '" + path + "'");
    f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w_ << "\" height=\"" << h_
      << "\" viewBox=\"0 0 " << w_ << " " << h_ << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << out_.str() << "</svg>\n";
    if (!f) throw std::runtime_error("error writing plot '" + path + "'");
  }

 private:
  double w_, h_;
  std::ostringstream out_;
};

// A plot area mapping data to pixels with axes, ticks and labels.
struct Axes {
  double x0, y0, w, h;  // pixel box
  double xmin, xmax, ymin, ymax;
  double px(double x) const { return x0 + (x - xmin) / (xmax - xmin) * w; }
  double py(double y) const { return y0 + h - (y - ymin) / (ymax - ymin) * h; }
  void draw(Svg& svg, const std::string& xlabel, const std::string& ylabel, int xticks, int yticks) const {
    svg.rect(x0, y0, w, h, "fill:none;stroke:#333;stroke-width:1");
    for (int i = 0; i <= xticks; ++i) {
      const double v = xmin + (xmax - xmin) * i / xticks;
      svg.line(px(v), y0 + h, px(v), y0 + h + 4, "stroke:#333");
      svg.line(px(v), y0, px(v), y0 + h, "stroke:#ddd;stroke-width:0.5");
      svg.text(px(v), y0 + h + 15, fmt("%g", std::round(v * 1e6) / 1e6), "text-anchor=\"middle\"");
    }
    for (int i = 0; i <= yticks; ++i) {
      const double v = ymin + (ymax - ymin) * i / yticks;
      svg.line(x0 - 4, py(v), x0, py(v), "stroke:#333");
      svg.line(x0, py(v), x0 + w, py(v), "stroke:#ddd;stroke-width:0.5");
      svg.text(x0 - 6, py(v) + 4, fmt("%g", std::round(v * 1e6) / 1e6), "text-anchor=\"end\"");
    }
    svg.text(x0 + w / 2, y0 + h + 30, xlabel, "text-anchor=\"middle\"");
    svg.text(x0 - 38, y0 + h / 2, ylabel,
             "text-anchor=\"middle\" transform=\"rotate(-90 " + fmt("%.1f", x0 - 38) + " " +
                 fmt("%.1f", y0 + h / 2) + ")\"");
  }
};

double rmse_of(const physics::SweepPlane& p, SignalKind kind, const SignalModel& m, double r_max, int& n) {
  double s = 0.0;
  n = 0;
  for (std::size_t i = 0; i < p.lateral_m.size(); ++i) {
    if (p.lateral_m[i] > r_max + 1e-9) continue;
    const double e = m.expected(kind, p.lateral_m[i], p.distal_m) - sample_value(p, kind, i);
    s += e * e;
    ++n;
  }
  return n > 0 ? std::sqrt(s / n) : 0.0;
}

}  // namespace

std::vector<PlaneRmse> compute_rmse(const std::vector<physics::SweepPlane>& planes,
                                    const SignalModel& numerical, const SignalModel& empirical,
                                    double lateral_max_m) {
  std::vector<PlaneRmse> rows;
  for (const physics::SweepPlane& p : planes) {
    PlaneRmse row;
    row.distal_m = p.distal_m;
    row.repeats = p.repeats;
    row.numerical_voltage_v = rmse_of(p, SignalKind::kRectifiedVoltage, numerical, lateral_max_m, row.points);
    row.numerical_current_a = rmse_of(p, SignalKind::kInputCurrent, numerical, lateral_max_m, row.points);
    row.empirical_voltage_v = rmse_of(p, SignalKind::kRectifiedVoltage, empirical, lateral_max_m, row.points);
    row.empirical_current_a = rmse_of(p, SignalKind::kInputCurrent, empirical, lateral_max_m, row.points);
    rows.push_back(row);
  }
  return rows;
}

std::string render_markdown(const std::vector<PlaneRmse>& rows, const std::string& preamble,
                            const std::string& appendix) {
  std::ostringstream md;
  md << preamble << "\n";
  auto table = [&](const char* title, bool numerical) {
    md << "### " << title << "\n\n"
       << "| Distal Separation (cm) | RMSE Voltage Signal (V) | RMSE Current Signal (mA) |\n"
       << "|---:|---:|---:|\n";
    double sv = 0.0, si = 0.0;
    for (const PlaneRmse& r : rows) {
      const double v = numerical ? r.numerical_voltage_v : r.empirical_voltage_v;
      const double i = numerical ? r.numerical_current_a : r.empirical_current_a;
      sv += v;
      si += i;
      md << "| " << fmt("%.0f", r.distal_m * 100.0) << " | " << sig3(v) << " | " << sig3(i * 1e3) << " |\n";
    }
    if (!rows.empty()) {
      md << "| mean | " << sig3(sv / rows.size()) << " | " << sig3(si * 1e3 / rows.size()) << " |\n";
    }
    md << "\n";
  };
  table("Numerical model vs plant sweeps (layout of the paper's Table 2)", true);
  table("Empirical model vs plant sweeps (layout of the paper's Table 3)", false);
  md << "### Ratio numerical RMSE / empirical RMSE\n\n"
     << "| Distal Separation (cm) | Voltage | Current |\n|---:|---:|---:|\n";
  for (const PlaneRmse& r : rows) {
    md << "| " << fmt("%.0f", r.distal_m * 100.0) << " | "
       << fmt("%.1f", r.numerical_voltage_v / std::max(r.empirical_voltage_v, 1e-12)) << "x | "
       << fmt("%.1f", r.numerical_current_a / std::max(r.empirical_current_a, 1e-12)) << "x |\n";
  }
  md << "\n" << appendix;
  return md.str();
}

void write_planes_svg(const std::string& path, SignalKind kind, const std::vector<physics::SweepPlane>& planes,
                      const SignalModel& numerical, const SignalModel& empirical, double lateral_max_m) {
  if (planes.empty()) throw std::invalid_argument("write_planes_svg: no planes");
  const double scale = display_scale(kind);
  double ymax = 0.0;
  for (const physics::SweepPlane& p : planes) {
    for (std::size_t i = 0; i < p.lateral_m.size(); ++i) {
      if (p.lateral_m[i] > lateral_max_m + 1e-9) continue;
      ymax = std::max({ymax, sample_value(p, kind, i) * scale,
                       numerical.expected(kind, p.lateral_m[i], p.distal_m) * scale});
    }
  }
  ymax = nice_ceiling(ymax);
  const int cols = std::min<int>(4, static_cast<int>(planes.size()));
  const int rows = (static_cast<int>(planes.size()) + cols - 1) / cols;
  const double pw = 230, ph = 160, mx = 60, my = 40, gap_x = 55, gap_y = 60;
  Svg svg(mx + cols * (pw + gap_x), 70 + rows * (ph + gap_y));
  svg.text(mx, 20, std::string(display_name(kind)) + " vs lateral misalignment: plant sweeps (averaged) and models",
           "font-size=\"14\" font-weight=\"bold\"");
  // Legend.
  const double ly = 36;
  svg.line(mx, ly, mx + 24, ly, "stroke:#555;stroke-width:3;stroke-opacity:0.5");
  svg.text(mx + 30, ly + 4, "measured (plant sweep)");
  svg.line(mx + 180, ly, mx + 204, ly, "stroke:#d62728;stroke-width:1.5;stroke-dasharray:5,3");
  svg.text(mx + 210, ly + 4, "numerical (eqs. 1-8)");
  svg.line(mx + 350, ly, mx + 374, ly, "stroke:#1f77b4;stroke-width:1.2");
  svg.text(mx + 380, ly + 4, "empirical (eq. 15 fit)");
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const physics::SweepPlane& p = planes[k];
    const int c = static_cast<int>(k) % cols;
    const int r = static_cast<int>(k) / cols;
    Axes ax{mx + c * (pw + gap_x), 60 + my * 0.5 + r * (ph + gap_y), pw, ph, 0.0, lateral_max_m * 100.0, 0.0, ymax};
    ax.draw(svg, "lateral r (cm)", std::string(display_unit(kind)), nice_ticks(ax.xmax), nice_ticks(ymax));
    svg.text(ax.x0 + pw - 6, ax.y0 + 14, "h = " + fmt("%.0f", p.distal_m * 100.0) + " cm",
             "text-anchor=\"end\" font-weight=\"bold\"");
    std::vector<std::pair<double, double>> meas, num, emp;
    for (std::size_t i = 0; i < p.lateral_m.size(); ++i) {
      const double rr = p.lateral_m[i];
      if (rr > lateral_max_m + 1e-9) continue;
      meas.emplace_back(ax.px(rr * 100.0), ax.py(sample_value(p, kind, i) * scale));
      num.emplace_back(ax.px(rr * 100.0), ax.py(std::min(ymax, numerical.expected(kind, rr, p.distal_m) * scale)));
      emp.emplace_back(ax.px(rr * 100.0), ax.py(std::min(ymax, empirical.expected(kind, rr, p.distal_m) * scale)));
    }
    svg.polyline(meas, "stroke:#555;stroke-width:3;stroke-opacity:0.5");
    svg.polyline(num, "stroke:#d62728;stroke-width:1.5;stroke-dasharray:5,3");
    svg.polyline(emp, "stroke:#1f77b4;stroke-width:1.2");
  }
  svg.save(path);
}

void write_measured_vs_predicted_svg(const std::string& path, SignalKind kind,
                                     const std::vector<physics::SweepPlane>& planes, const SignalModel& model,
                                     const std::string& model_label, double lateral_max_m) {
  if (planes.empty()) throw std::invalid_argument("write_measured_vs_predicted_svg: no planes");
  const double scale = display_scale(kind);
  double vmax = 0.0;
  for (const physics::SweepPlane& p : planes) {
    for (std::size_t i = 0; i < p.lateral_m.size(); ++i) {
      if (p.lateral_m[i] > lateral_max_m + 1e-9) continue;
      vmax = std::max({vmax, sample_value(p, kind, i) * scale, model.expected(kind, p.lateral_m[i], p.distal_m) * scale});
    }
  }
  vmax = nice_ceiling(vmax);
  Svg svg(600, 520);
  svg.text(20, 22, std::string(display_name(kind)) + ": measured vs predicted, " + model_label,
           "font-size=\"14\" font-weight=\"bold\"");
  Axes ax{70, 50, 400, 400, 0.0, vmax, 0.0, vmax};
  ax.draw(svg, std::string("predicted (") + display_unit(kind) + ")",
          std::string("measured (") + display_unit(kind) + ")", nice_ticks(vmax), nice_ticks(vmax));
  svg.line(ax.px(0), ax.py(0), ax.px(vmax), ax.py(vmax), "stroke:#999;stroke-width:1.5");
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const physics::SweepPlane& p = planes[k];
    const char* colour = kPalette[k % 10];
    for (std::size_t i = 0; i < p.lateral_m.size(); i += 3) {  // every 3 mm keeps the file small
      if (p.lateral_m[i] > lateral_max_m + 1e-9) continue;
      svg.circle(ax.px(model.expected(kind, p.lateral_m[i], p.distal_m) * scale),
                 ax.py(sample_value(p, kind, i) * scale), 1.6, colour);
    }
    svg.rect(485, 60 + 18 * k, 10, 10, std::string("fill:") + colour);
    svg.text(500, 69 + 18 * k, fmt("%.0f cm", p.distal_m * 100.0));
  }
  svg.text(485, 52, "h");
  svg.save(path);
}

}  // namespace ipt::model
