// Bursty radio loss: a two-state Gilbert-Elliott channel, stepped once per frame.
// In GOOD the link loses loss_good of frames, in BAD loss_bad; the state flips GOOD->BAD with
// p_good_to_bad and BAD->GOOD with p_bad_to_good before each frame, so the mean burst length is
// 1 / p_bad_to_good frames and the long-run loss is
//   (p_bad_to_good * loss_good + p_good_to_bad * loss_bad) / (p_good_to_bad + p_bad_to_good).
#pragma once

#include <random>

namespace ipt::node_sim {

struct GilbertElliottParams {
  double p_good_to_bad{0.05};
  double p_bad_to_good{0.3};
  double loss_good{0.02};
  double loss_bad{0.6};
  double stationary_loss() const {
    const double s = p_good_to_bad + p_bad_to_good;
    return s > 0.0 ? (p_bad_to_good * loss_good + p_good_to_bad * loss_bad) / s : loss_good;
  }
};

class GilbertElliott {
 public:
  explicit GilbertElliott(GilbertElliottParams p) : p_(p) {}
  // Steps the state, then draws whether this frame is lost. Exactly two uniform draws per call,
  // so a seed gives the same loss pattern whatever the caller does with the result.
  bool lose(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double flip = u(rng);
    bad_ = bad_ ? !(flip < p_.p_bad_to_good) : flip < p_.p_good_to_bad;
    return u(rng) < (bad_ ? p_.loss_bad : p_.loss_good);
  }
  bool bad() const { return bad_; }
  const GilbertElliottParams& params() const { return p_; }

 private:
  GilbertElliottParams p_;
  bool bad_{false};
};

}  // namespace ipt::node_sim
