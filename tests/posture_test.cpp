// Posture descriptors (motion/posture.hpp) and the descriptor goal of the transfer
// (transfer/posture_goal.hpp, PostureGoal::descriptors): the rig is found from the
// topology on the procedural and the Bandai skeleton, each descriptor moves the way its
// name says, and the solved posture change reaches the goal closer than the spectral one.
#include <doctest/doctest.h>

#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/posture.hpp"
#include "stylefill/transfer/posture_goal.hpp"
#include "stylefill/transfer/style_delta.hpp"
#include "enhance_support.hpp"
#include "transfer_support.hpp"

namespace {

std::string joint_name(const Skeleton& sk, int j) { return j >= 0 ? sk.joint(j).name : "-"; }

// Adds `degrees` to one Euler rotation channel of `joint` on every frame.
Animation bent(Animation a, const std::string& joint, Channel axis, double degrees) {
  const int j = a.skeleton->find(joint);
  REQUIRE(j >= 0);
  int c = -1;
  for (int k = 0; k < static_cast<int>(a.skeleton->channels(j).size()); ++k)
    if (a.skeleton->channels(j)[k] == axis) c = a.skeleton->channel_begin(j) + k;
  REQUIRE(c >= 0);
  for (double& v : a.channel(c)) v += degrees;
  return a;
}

}  // namespace

TEST_CASE("posture: the rig of the procedural skeleton, from its topology") {
  const Animation walk = action("walk");
  const auto rig = posture_rig(walk, 1);
  REQUIRE(rig);
  const Skeleton& sk = *walk.skeleton;
  CHECK(joint_name(sk, rig->pelvis) == "Hips");
  CHECK(joint_name(sk, rig->trunk_top) == "Chest");
  CHECK(joint_name(sk, rig->head_base) == "Neck");
  CHECK(joint_name(sk, rig->head_end) == "Head");
  CHECK(joint_name(sk, rig->legs[0][0]) == "LeftUpLeg");
  CHECK(joint_name(sk, rig->legs[0][1]) == "LeftLeg");
  CHECK(joint_name(sk, rig->legs[0][2]) == "LeftFoot");
  CHECK(joint_name(sk, rig->arms[1][0]) == "RightArm");
  CHECK(joint_name(sk, rig->arms[1][1]) == "RightForeArm");
  CHECK(joint_name(sk, rig->arms[1][2]) == "RightHand");
}

TEST_CASE("posture: each descriptor moves the way its name says") {
  const Animation walk = action("walk");
  const auto rig = posture_rig(walk, 1);
  REQUIRE(rig);
  const Eigen::VectorXd base = posture_descriptors(walk, *rig, 1);
  CHECK(base[1] > 0.9);   // the trunk points up
  CHECK(base[3] > 0.9);   // so does the head
  CHECK(base[8] < -0.8);  // a walk's knees are nearly straight (cos near -1)
  CHECK(base[11] > 0.3);  // the pelvis is well above the floor
  // Bending both elbows by 40° raises the elbow cosine; it leaves the legs alone.
  const Eigen::VectorXd elbows =
      posture_descriptors(bent(bent(walk, "LeftForeArm", Channel::Xrotation, -40), "RightForeArm", Channel::Xrotation, -40), *rig, 1);
  CHECK(elbows[4] > base[4] + 0.2);
  CHECK(elbows[8] == doctest::Approx(base[8]).epsilon(1e-9));
  // Leaning the spine forward (about X) tips the trunk and the head forward or back, and
  // lowers where the head is; the hips and the legs are where they were.
  const Eigen::VectorXd lean = posture_descriptors(bent(walk, "Spine", Channel::Xrotation, 30), *rig, 1);
  CHECK(std::abs(lean[0] - base[0]) > 0.2);
  CHECK(std::abs(lean[2] - base[2]) > 0.3);
  CHECK(lean[12] < base[12] - 0.02);
  CHECK(lean[11] == doctest::Approx(base[11]).epsilon(1e-9));
  // The stride parameter samples frames: the mean stays close.
  const Eigen::VectorXd sampled = posture_descriptors(walk, *rig, 1, 4);
  CHECK((sampled - base).cwiseAbs().maxCoeff() < 0.05);
}

TEST_CASE("posture (Bandai): the rig of the real skeleton") {
  const auto files = test::bandai_files();
  if (files.empty()) return;
  test::TempDir dir("posture-bandai");
  const fs::path db = dir.path / "c.db";
  REQUIRE(import_bandai(db));
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  auto a = c->load_animation(1);
  REQUIRE(a.ok());
  const auto rig = posture_rig(*a, 1);
  REQUIRE(rig);
  const Skeleton& sk = *a->skeleton;
  CHECK(joint_name(sk, rig->pelvis) == "Hips");
  CHECK(joint_name(sk, rig->trunk_top) == "Chest");
  CHECK(joint_name(sk, rig->head_base) == "Neck");
  CHECK(joint_name(sk, rig->head_end) == "Head");
  CHECK(joint_name(sk, rig->legs[0][0]).rfind("UpperLeg_", 0) == 0);
  CHECK(joint_name(sk, rig->legs[0][1]).rfind("LowerLeg_", 0) == 0);
  CHECK(joint_name(sk, rig->legs[0][2]).rfind("Foot_", 0) == 0);
  CHECK(joint_name(sk, rig->arms[0][0]).rfind("UpperArm_", 0) == 0);
  CHECK(joint_name(sk, rig->arms[0][1]).rfind("LowerArm_", 0) == 0);
  CHECK(joint_name(sk, rig->arms[0][2]).rfind("Hand_", 0) == 0);
}

TEST_CASE("posture goal: the solved posture change moves the descriptors closer to the goal than the spectral one") {
  // Styles learned from walk and wave, applied to a squat: the goal is the mean
  // descriptor change of the two pairs (equal weights).
  const Animation walk = action("walk"), wave = action("wave", 3.3), squat = action("squat", 3.7);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "tired", styled(walk, "tired")),
                                 lib(3, "wave", "neutral", wave), lib(4, "wave", "tired", styled(wave, "tired"))};
  TransferSettings st;
  spectral::FftPlans plans;
  auto db = StyleDb::build(clips, "neutral", "tired", st, plans);
  REQUIRE(db.ok());
  const auto target = motion_of(squat);
  std::vector<const ClipSpectrum*> spectra;
  for (std::size_t c = 0; c < (*db)->clips().size(); ++c) spectra.push_back(&(*db)->clip_spectrum_of(static_cast<int>(c)));
  std::vector<std::array<int, 2>> pairs;
  for (const StylePair& p : (*db)->pairs()) pairs.push_back({p.styled, p.neutral});
  const std::vector<double> w(pairs.size(), 1.0);
  const StyleDelta spectral = blend_pairs(spectra, pairs, w, {}, 1, *target, st.ratio_prior);
  // The descriptors of the target with a posture change added to its DOF means.
  const auto rig = posture_rig(compose(*target), 1);
  REQUIRE(rig);
  auto shifted = [&](const StyleDelta& d) {
    Motion m = *target;
    for (int k = 0; k < m.dof_count(); ++k)
      for (double& v : m.dof(k)) v += d.dmu[k];
    return posture_descriptors(compose(m), *rig, 1);
  };
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(kPostureDescriptors);
  for (const StylePair& p : (*db)->pairs()) {
    auto d = [&](int c) {
      const Animation a = compose(*(*db)->clips()[c].motion);
      return posture_descriptors(a, *posture_rig(a, 1), 1);
    };
    goal += (d(p.styled) - d(p.neutral)) / static_cast<double>((*db)->pairs().size());
  }
  const Eigen::VectorXd base = posture_descriptors(compose(*target), *rig, 1);
  for (double lambda : {0.01, 1.0}) {
    CAPTURE(lambda);
    st.posture_lambda = lambda;
    StyleDelta solved = spectral;
    REQUIRE(solve_posture_goal(*target, **db, w, st, solved).ok());
    const double miss_solved = (shifted(solved) - base - goal).norm(), miss_spectral = (shifted(spectral) - base - goal).norm();
    CHECK(miss_solved < miss_spectral);
    // Only the posture changes: ΔR and the amplitude ratios are the spectral ones.
    CHECK(solved.dR == spectral.dR);
    CHECK(solved.ratio == spectral.ratio);
  }
  // A larger ridge stays nearer the spectral change.
  st.posture_lambda = 0.01;
  StyleDelta loose = spectral;
  REQUIRE(solve_posture_goal(*target, **db, w, st, loose).ok());
  st.posture_lambda = 100;
  StyleDelta tight = spectral;
  REQUIRE(solve_posture_goal(*target, **db, w, st, tight).ok());
  double far = 0, near = 0;
  for (std::size_t k = 0; k < spectral.dmu.size(); ++k) {
    far += std::abs(loose.dmu[k] - spectral.dmu[k]);
    near += std::abs(tight.dmu[k] - spectral.dmu[k]);
  }
  CHECK(near < far);
}
