#pragma once
// The content judge: does a clip still perform its action? An action classifier trained
// on real clips only. Each action's prototype is the mean feature vector of its neutral
// clips (a held-out action's neutral clips are visible: they are the fill's inputs); a
// clip is read as the action of the nearest prototype, with each feature scaled by how
// much styles move it within an action (the spread of styled clips about their action's
// prototype over the training actions), so a style's posture change counts for less
// than a change of what is performed. A fill keeps its action when the judge reads it so
// at least kContentKeep times as often as the unchanged neutral input; a copy of another
// action's real clip (the copy control) must fail that.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace stylefill::eval {

constexpr double kContentKeep = 0.9;

class ContentJudge {
 public:
  // `neutral`: feature vectors of neutral clips with their actions (every action that
  // may be asked about); `styled`: styled clips of the training actions with theirs.
  // An action of `styled` without neutral clips is left out of the spread.
  static ContentJudge train(const std::vector<Eigen::VectorXd>& neutral, const std::vector<std::string>& neutral_actions,
                            const std::vector<Eigen::VectorXd>& styled, const std::vector<std::string>& styled_actions);
  // The action `x` reads as (raw clip_features, not centred).
  std::string action(const Eigen::VectorXd& x) const;

 private:
  std::map<std::string, Eigen::VectorXd> prototype_;
  Eigen::VectorXd inv_scale_;
};

}  // namespace stylefill::eval
