// Pictures for people: posed hands (spheres and cylinders, like the paper's Fig. 5)
// and histograms, drawn with Cairo into PNG files.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/sim/hand_model.h"

namespace ft::render {

struct HandView {
  std::string title;
  sim::HandParams hand;
  sim::Dof q{};
  bool markers = true;  ///< draw the train20 skin markers and the rigid body
};

/// A grid of posed hands, each seen from the same three-quarter dorsal viewpoint at one scale.
void hand_grid_png(const std::string& path, const std::vector<HandView>& views, int cols, int cell = 300);

struct Histogram {
  std::string title;
  std::vector<double> values;  ///< degrees
  double lo = 0, hi = 0;       ///< joint limits, drawn as lines
};
/// Small histograms in a grid, one per joint angle.
void histograms_png(const std::string& path, const std::vector<Histogram>& h, int cols);

struct Series {
  std::string name;
  std::vector<double> x, y;
};
/// Lines of y against x with a legend (log10 y axis when log_y).
void line_plot_png(const std::string& path, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                   const std::vector<Series>& series, bool log_y = true);

}  // namespace ft::render
