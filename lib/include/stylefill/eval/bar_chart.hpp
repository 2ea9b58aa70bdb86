#pragma once
// A grouped bar chart drawn directly as SVG, for the evaluation reports (no plotting
// dependency): one group per label on the x axis, one bar per series, values in [0, 1]
// shown as percentages; and the reports' percentage format.

#include <string>
#include <vector>

namespace stylefill::eval {

struct BarChart {
  std::string title;                        // above the legend
  std::vector<std::string> groups;          // x-axis labels
  std::vector<std::string> series;          // legend entries
  std::vector<std::vector<double>> values;  // [group][series], each in [0, 1]
};

std::string bar_chart_svg(const BarChart& chart);

// A fraction as the reports print it: 0.371 -> "37.1%".
std::string percent_text(double fraction);
// A number with `decimals` digits after the point: fixed_text(0.12345, 3) -> "0.123".
std::string fixed_text(double v, int decimals);

}  // namespace stylefill::eval
