#pragma once
// The judges' frame of reference: a style is how a clip departs from its action's mean
// over styles. Each clip set is read against its own centre (the training actions'
// real clips against theirs, a held-out action's real clips against theirs, a method's
// fills against the mean of that method's fills of the action), so the action's content
// cancels and what is left is the difference between styles. A fill's centre never
// includes a held-out real clip.

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

namespace stylefill::eval {

// The mean over distinct styles of each style's mean feature vector: styles weigh the
// same whatever their take counts. `x` and `styles` are parallel and not empty.
Eigen::VectorXd action_centre(std::span<const Eigen::VectorXd> x, std::span<const std::string> styles);

// A judge's training rows: clips centred on their set's action_centre, with their
// styles and each row's group (its family, for choosing the ridge weight).
struct CentredRows {
  std::vector<Eigen::VectorXd> x;
  std::vector<std::string> styles, groups;
  // Appends one action's clips `x` (styles parallel), centred on their own centre.
  void add(std::span<const Eigen::VectorXd> x, std::span<const std::string> styles, const std::string& group);
};

}  // namespace stylefill::eval
