#include "stylefill/eval/bar_chart.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>

namespace stylefill::eval {

std::string bar_chart_svg(const BarChart& c) {
  const char* colors[] = {"#222222", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  const int group_w = 14 * static_cast<int>(c.series.size()) + 10, H = 220, left = 40, top = 20;
  const int W = left + group_w * static_cast<int>(c.groups.size()) + 220;
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H + 80
      << "' font-family='sans-serif' font-size='10'>\n";
  for (int g = 0; g <= 4; ++g) {
    const int y = top + H - g * H / 4;
    svg << "<line x1='" << left << "' x2='" << W - 220 << "' y1='" << y << "' y2='" << y << "' stroke='#ddd'/>"
        << "<text x='5' y='" << y + 3 << "'>" << g * 25 << "%</text>\n";
  }
  for (std::size_t gi = 0; gi < c.groups.size(); ++gi) {
    const int x0 = left + static_cast<int>(gi) * group_w;
    for (std::size_t k = 0; k < c.series.size(); ++k) {
      const double v = gi < c.values.size() && k < c.values[gi].size() ? std::clamp(c.values[gi][k], 0.0, 1.0) : 0.0;
      const int bh = static_cast<int>(v * H);
      svg << "<rect x='" << x0 + 14 * k << "' y='" << top + H - bh << "' width='12' height='" << bh << "' fill='"
          << colors[k % 9] << "'/>\n";
    }
    svg << "<text transform='translate(" << x0 + group_w / 2 << "," << top + H + 10 << ") rotate(40)'>" << c.groups[gi]
        << "</text>\n";
  }
  svg << "<text x='" << W - 210 << "' y='" << top - 6 << "'>" << c.title << "</text>\n";
  for (std::size_t k = 0; k < c.series.size(); ++k)
    svg << "<rect x='" << W - 210 << "' y='" << top + 14 * k << "' width='10' height='10' fill='" << colors[k % 9]
        << "'/><text x='" << W - 195 << "' y='" << top + 14 * k + 9 << "'>" << c.series[k] << "</text>\n";
  svg << "</svg>\n";
  return svg.str();
}

std::string percent_text(double fraction) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100.0 * fraction << "%";
  return s.str();
}

std::string fixed_text(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

}  // namespace stylefill::eval
