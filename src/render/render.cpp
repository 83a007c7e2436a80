#include "fingertrack/render/render.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ft::render {

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Surface {
  cairo_surface_t* s;
  cairo_t* cr;
  Surface(int w, int h) : s(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h)), cr(cairo_create(s)) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
  }
  ~Surface() {
    cairo_destroy(cr);
    cairo_surface_destroy(s);
  }
  void save(const std::string& path) {
    if (cairo_surface_write_to_png(s, path.c_str()) != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error(path + ": cannot write PNG");
  }
};

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool centre = false) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, centre ? x - e.width / 2 - e.x_bearing : x, y);
  cairo_show_text(cr, s.c_str());
}

struct Item {
  double depth;
  int kind;  // 0 bone, 1 joint, 2 marker, 3 body marker
  Eigen::Vector2d a, b;
  double r;
  int finger;
};

const double kColours[5][3] = {{0.85, 0.33, 0.10}, {0.00, 0.45, 0.74}, {0.47, 0.67, 0.19}, {0.49, 0.18, 0.56}, {0.93, 0.69, 0.13}};
}  // namespace

void hand_grid_png(const std::string& path, const std::vector<HandView>& views, int cols, int cell) {
  const int rows = static_cast<int>((views.size() + cols - 1) / cols);
  Surface sf(cols * cell, rows * cell);
  cairo_t* cr = sf.cr;
  // Three-quarter view from the dorsal, radial side; screen x right, y down.
  // Base: hand z (ulnar) to screen right, hand x (distal) up, hand y (dorsal) towards the viewer.
  Mat3 base;
  base << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const Mat3 view = (Eigen::AngleAxisd(35 * kDeg, Vec3::UnitX()) * Eigen::AngleAxisd(-50 * kDeg, Vec3::UnitY())).toRotationMatrix() * base;
  // One scale for all cells, so that sizes compare.
  const double px_per_m = cell / 0.26;
  for (size_t v = 0; v < views.size(); ++v) {
    const auto& hv = views[v];
    const double ox = (v % cols) * cell + cell / 2.0, oy = (v / cols) * cell + cell * 0.68;
    sim::HandState st;
    sim::forward_kinematics(hv.hand, hv.q, st);
    std::array<Vec3, kJoints> mk;
    sim::skin_markers(hv.hand, st, {}, mk);
    // Centre on the palm.
    const Vec3 centre = 0.5 * (st.wrist + st.joint[joint_index(2, 0)]);
    auto proj = [&](const Vec3& p, double& depth) {
      const Vec3 q = view * (p - centre);
      depth = q.z();
      return Eigen::Vector2d(ox + q.x() * px_per_m, oy - q.y() * px_per_m);
    };
    std::vector<Item> items;
    const double bone_r = hv.hand.hand_length * 0.022 * px_per_m;
    auto bone = [&](const Vec3& a, const Vec3& b, int f, double scale = 1.0) {
      double da, db;
      const auto pa = proj(a, da), pb = proj(b, db);
      items.push_back({(da + db) / 2, 0, pa, pb, bone_r * scale, f});
    };
    for (int f = 0; f < kFingers; ++f) {
      bone(f == 0 ? st.wrist : st.joint[joint_index(f, 0)], f == 0 ? st.joint[joint_index(0, 0)] : st.wrist, f, 0.8);
      for (int l = 0; l < 3; ++l) bone(st.joint[joint_index(f, l)], st.joint[joint_index(f, l + 1)], f, 1.0 - 0.12 * l);
      for (int l = 0; l < kLevels; ++l) {
        double d;
        const auto p = proj(st.joint[joint_index(f, l)], d);
        items.push_back({d, 1, p, p, bone_r * 1.6, f});
        if (hv.markers) {
          const auto m = proj(mk[joint_index(f, l)], d);
          items.push_back({d, 2, m, m, std::max(2.0, hv.hand.marker_radius * px_per_m), f});
        }
      }
    }
    for (int f = 1; f + 1 < kFingers; ++f) bone(st.joint[joint_index(f, 0)], st.joint[joint_index(f + 1, 0)], f, 0.6);
    if (hv.markers)
      for (const auto& bm : hv.hand.body_markers) {
        double d;
        const auto p = proj(hv.hand.hand_T_body * bm.p_body, d);
        items.push_back({d, 3, p, p, std::max(2.5, 0.006 * px_per_m), -1});
      }
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.depth < b.depth; });
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    for (const auto& it : items) {
      const double* c = it.finger >= 0 ? kColours[it.finger] : nullptr;
      if (it.kind == 0) {
        cairo_set_line_width(cr, 2 * it.r);
        cairo_set_source_rgb(cr, 0.80, 0.80, 0.82);
        cairo_move_to(cr, it.a.x(), it.a.y());
        cairo_line_to(cr, it.b.x(), it.b.y());
        cairo_stroke(cr);
        cairo_set_line_width(cr, 1.0);
        cairo_set_source_rgb(cr, 0.55, 0.55, 0.58);
      } else if (it.kind == 1) {
        cairo_pattern_t* g = cairo_pattern_create_radial(it.a.x() - it.r / 3, it.a.y() - it.r / 3, it.r / 5, it.a.x(), it.a.y(), it.r);
        cairo_pattern_add_color_stop_rgb(g, 0, std::min(1.0, c[0] + 0.4), std::min(1.0, c[1] + 0.4), std::min(1.0, c[2] + 0.4));
        cairo_pattern_add_color_stop_rgb(g, 1, c[0] * 0.7, c[1] * 0.7, c[2] * 0.7);
        cairo_set_source(cr, g);
        cairo_arc(cr, it.a.x(), it.a.y(), it.r, 0, 2 * M_PI);
        cairo_fill(cr);
        cairo_pattern_destroy(g);
      } else {
        cairo_set_source_rgb(cr, it.kind == 2 ? 0.1 : 0.35, 0.1, 0.1);
        cairo_arc(cr, it.a.x(), it.a.y(), it.r, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, (v % cols) * cell + cell / 2.0, (v / cols) * cell + 20, hv.title, 14, true);
  }
  sf.save(path);
}

void histograms_png(const std::string& path, const std::vector<Histogram>& hs, int cols) {
  const int cw = 260, ch = 170;
  const int rows = static_cast<int>((hs.size() + cols - 1) / cols);
  Surface sf(cols * cw, rows * ch);
  cairo_t* cr = sf.cr;
  for (size_t i = 0; i < hs.size(); ++i) {
    const auto& h = hs[i];
    const double x0 = (i % cols) * cw + 30, y0 = (i / cols) * ch + 30, w = cw - 45, hh = ch - 60;
    const double lo = std::min(h.lo, -30.0), hi = std::max(h.hi, 30.0) + 5;
    const int nb = 40;
    std::vector<double> bins(nb, 0);
    for (double v : h.values) {
      const int b = static_cast<int>((v - lo) / (hi - lo) * nb);
      if (b >= 0 && b < nb) bins[b] += 1;
    }
    const double mx = std::max(1.0, *std::max_element(bins.begin(), bins.end()));
    cairo_set_source_rgb(cr, 0.2, 0.4, 0.7);
    for (int b = 0; b < nb; ++b) {
      const double bh = bins[b] / mx * hh;
      cairo_rectangle(cr, x0 + b * w / nb, y0 + hh - bh, w / nb - 1, bh);
    }
    cairo_fill(cr);
    auto xpos = [&](double v) { return x0 + (v - lo) / (hi - lo) * w; };
    cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
    cairo_set_line_width(cr, 1.5);
    for (double l : {h.lo, h.hi}) {
      cairo_move_to(cr, xpos(l), y0);
      cairo_line_to(cr, xpos(l), y0 + hh);
    }
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, x0, y0 + hh + 0.5);
    cairo_line_to(cr, x0 + w, y0 + hh + 0.5);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, x0 + w / 2, y0 - 10, h.title, 12, true);
    for (double t = std::ceil(lo / 30) * 30; t <= hi; t += 30) text(cr, xpos(t), y0 + hh + 14, std::to_string(static_cast<int>(t)), 10, true);
  }
  sf.save(path);
}

void line_plot_png(const std::string& path, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                   const std::vector<Series>& series, bool log_y) {
  const int W = 900, H = 560, L = 80, R = 230, T = 50, B = 60;
  Surface sf(W, H);
  cairo_t* cr = sf.cr;
  double x0 = 0, x1 = 1e-9, y0 = 1e300, y1 = -1e300;
  auto ty = [&](double v) { return log_y ? std::log10(std::max(v, 1e-9)) : v; };
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  if (!(y1 > y0)) y1 = y0 + 1;
  if (log_y) y0 = std::floor(y0 * 4) / 4, y1 = std::ceil(y1 * 4) / 4;
  auto px = [&](double v) { return L + (v - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double v) { return H - B - (ty(v) - y0) / (y1 - y0) * (H - T - B); };
  cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  cairo_set_line_width(cr, 1);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, L, T, W - L - R, H - T - B);
  cairo_stroke(cr);
  text(cr, W / 2.0 - R / 2.0, 30, title, 16, true);
  text(cr, W / 2.0 - R / 2.0, H - 15, xlabel, 13, true);
  cairo_save(cr);
  cairo_translate(cr, 22, H / 2.0);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, 0, 0, ylabel, 13, true);
  cairo_restore(cr);
  for (int i = 0; i <= 5; ++i) {
    const double xv = x0 + (x1 - x0) * i / 5;
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", xv);
    text(cr, px(xv), H - B + 18, b, 11, true);
  }
  for (int i = 0; i <= 6; ++i) {
    const double yv = y0 + (y1 - y0) * i / 6;
    const double val = log_y ? std::pow(10, yv) : yv;
    char b[32];
    std::snprintf(b, sizeof b, val < 10 ? "%.2f" : "%.0f", val);
    const double yp = H - B - (yv - y0) / (y1 - y0) * (H - T - B);
    text(cr, L - 45, yp + 4, b, 11);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, L, yp);
    cairo_line_to(cr, W - R, yp);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
  }
  static const double pal[10][3] = {{0.12, 0.47, 0.71}, {1.0, 0.5, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16}, {0.58, 0.4, 0.74},
                                    {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.5, 0.5, 0.5}, {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}};
  for (size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    const double* c = pal[k % 10];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, k < 10 ? 2.0 : 1.0);
    if (k >= 10) {
      const double dash[] = {6, 3};
      cairo_set_dash(cr, dash, 2, 0);
    }
    for (size_t i = 0; i < s.x.size(); ++i) (i ? cairo_line_to : cairo_move_to)(cr, px(s.x[i]), py(s.y[i]));
    cairo_stroke(cr);
    cairo_move_to(cr, W - R + 15, T + 15 + 18.0 * k);
    cairo_line_to(cr, W - R + 40, T + 15 + 18.0 * k);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, W - R + 46, T + 19 + 18.0 * k, s.name, 11);
  }
  sf.save(path);
}

}  // namespace ft::render
