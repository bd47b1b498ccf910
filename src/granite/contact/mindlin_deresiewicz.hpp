#pragma once
// mindlin-deresiewicz: Hertz normal force with Mindlin's tangential law and the unloading and
// reloading branches of Mindlin & Deresiewicz (J. Appl. Mech. 20, 1953; Johnson, Contact
// Mechanics, section 7.3):
//   virgin loading  k_t = k_t0 (1 - T / (mu N))^(1/3)
//   unloading       k_t = k_t0 (1 - (T* - T) / (2 mu N))^(1/3)     from the turning point T*
//   reloading       k_t = k_t0 (1 - (T - T**) / (2 mu N))^(1/3)    from the turning point T**
//   k_t0 = 8 G* a,  |T| <= mu N
// Turning-point memory follows Masing's rules: each reversal pushes a turning point; a branch
// that comes back to the turning point where the previous branch began closes that loop and the
// older branch goes on (a first unloading branch from T* rejoins the virgin curve at -T*).
// Up to `depth` are kept; past that the oldest pair is dropped, which can only shorten a memory
// nobody can resolve at that depth. Full sliding erases the memory.
// Varying normal force and a turning direction in 3-D: projected_tangential.hpp.
// The engine vectorises the law: its history is plain numbers (columns), and the common step
// (along the current branch after at most one reversal, through at most one closed loop, sliding
// or not) is branch-free (advance_common); a lane that needs what the common step does not do is
// flagged and evaluated again by `evaluate`, whose exact walk starts with the same common step.
#include <array>

#include "granite/contact/hertz_family.hpp"
#include "granite/contact/masing.hpp"
#include "granite/contact/projected_tangential.hpp"

namespace granite::contact {

struct TurningPoints {
  static constexpr int depth = 8;
  std::array<double, depth> xi{};  // T / (mu N), newest first; zero past `count`
  double count = 0.0;              // how many are held (a whole number: the history is numbers only)
  // +-1, of the branch that starts at xi[0] (0 when empty): branches alternate, so the one from
  // xi[k] goes in direction (-1)^k.
  double direction = 0.0;

  [[gnu::always_inline]] void scale(double factor) {
#pragma GCC unroll 8
    for (double& x : xi) x *= factor;
  }
  void forget() { *this = {}; }
  [[gnu::always_inline]] void forget_if(bool c) {
#pragma GCC unroll 8
    for (double& x : xi) x = c ? 0.0 : x;
    count = c ? 0.0 : count;
    direction = c ? 0.0 : direction;
  }
  // Moves xi by dz through any number of turning points; returns the slip. The common step where
  // it applies, else the walk.
  double advance(double& now, double dz);
  // The exact walk alone, one turning point at a time.
  double walk(double& now, double dz);
  // The common step, branch-free: along the current branch, after at most one reversal, through
  // at most one closed loop (the older branch then goes on), without reaching a second turning
  // point or a Masing branch's end (the virgin curve may reach full slip). `done` is 0 when the
  // step needs the exact walk (else 1: a number, as the vectoriser keeps the lane's other flags);
  // the memory and xi are then not to be used.
  [[gnu::always_inline]] double advance_common(double& now, double dz, double& done) {
    const bool moving = dz != 0.0;
    const double d = dz > 0.0 ? 1.0 : -1.0;
    // Bitwise & and |, not && and ||: the vectoriser takes masks, not branches.
    push_if(moving & (((count == 0.0) & (now * d < 0.0)) | ((count != 0.0) & (direction != d))), now, d);
    const bool virgin = count == 0.0;
    const bool first_has_target = has_target(d);
    const double first_target = target();
    const double step = std::abs(dz);
    const masing::BranchStep s = masing::branch_step(now, virgin ? 0.0 : xi[0], d, !virgin, step, first_has_target, first_target);
    // A Masing branch that reaches its target closes that loop: the rest of the step goes on along
    // the older branch (the virgin curve once the memory is empty), in the same direction.
    const bool closes = moving & (!virgin) & s.reached & first_has_target;
    const double rest = closes ? masing::overshoot(s, step, masing::u23_of(s.stop_u), 2.0) : 0.0;
    close_if(closes);
    const bool virgin_after = count == 0.0;
    const masing::BranchStep s2 =
        masing::branch_step(first_target, virgin_after ? 0.0 : xi[0], d, !virgin_after, rest, has_target(d), target());
    const bool goes_on = closes & (rest > 0.0);
    // The walk's cases: a second turning point ahead, and a return to the virgin curve on the side
    // away from the move (the 3-D update can carry xi past a turning point), a reversal there.
    const bool second_done = (!goes_on) | (virgin_after & (first_target * d >= 0.0)) | ((!virgin_after) & (!s2.reached));
    done = ((!moving) | virgin | (!s.reached) | (closes & second_done)) ? 1.0 : 0.0;
    now = goes_on ? s2.xi : moving ? s.xi : now;
    const double slip = goes_on ? masing::overshoot(s2, rest, 0.0, 1.0) : masing::overshoot(s, step, 0.0, 1.0);
    const bool slips = (goes_on & virgin_after & s2.reached) | ((!goes_on) & moving & virgin & s.reached);
    return slips ? slip : 0.0;
  }

 private:
  // Pushes a turning point where a branch in direction d starts, dropping the oldest pair when full.
  [[gnu::always_inline]] void push_if(bool c, double at, double d) {
    const double held = (count == depth ? depth - 2.0 : count) + 1.0;
#pragma GCC unroll 8
    for (int k = depth - 1; k > 0; --k) xi[k] = c ? (k < held ? xi[k - 1] : 0.0) : xi[k];
    xi[0] = c ? at : xi[0];
    count = c ? held : count;
    direction = c ? d : direction;
  }
  // Whether the branch in direction d from xi[0] has a target, and where: the loop this branch
  // closes, at the previous turning point, or for the first branch the mirror of its own
  // start, where it meets the virgin curve. A lone branch that starts on the side it moves to never
  // meets the virgin curve (that happens only once the oldest pair was dropped): it runs on until
  // Coulomb stops it.
  [[gnu::always_inline]] bool has_target(double d) const { return (count != 0.0) & ((count >= 2.0) | (xi[0] * d < 0.0)); }
  [[gnu::always_inline]] double target() const { return count >= 2.0 ? xi[1] : -xi[0]; }
  // Closes the newest loop when c: drops the two newest turning points, or the only one (the
  // first branch has met the virgin curve).
  [[gnu::always_inline]] void close_if(bool c) {
    const bool two = c & (count >= 2.0), one = c & (count < 2.0);
#pragma GCC unroll 8
    for (int k = 0; k < depth; ++k) {
      const double after_one = k + 1 < depth ? xi[k + 1] : 0.0, after_two = k + 2 < depth ? xi[k + 2] : 0.0;
      xi[k] = two ? after_two : one ? after_one : xi[k];
    }
    count = two ? count - 2.0 : one ? count - 1.0 : count;
    direction = count == 0.0 ? 0.0 : direction;
  }
};

class MindlinDeresiewiczLaw {
 public:
  static constexpr const char* name = "mindlin-deresiewicz";

  struct Parameters {
    double restitution = 1.0;  // e in [0, 1]; 1 is no damping
    FrictionBound friction_bound = FrictionBound::total;
  };
  struct History : ProjectedSpring, TurningPoints {};
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  static constexpr auto parameter_schema() {
    return std::tuple{restitution_parameter<Parameters>(), friction_bound_parameter<Parameters>()};
  }
  static constexpr auto history_schema() {
    return std::tuple_cat(projected_spring_schema(),
                          std::tuple{history_field("turning_points", &TurningPoints::xi, HistoryTransform::turning_points,
                                                   "the turning points of the 1-D curve, T / (mu N), newest first"),
                                     history_field("turning_count", &TurningPoints::count, HistoryTransform::scalar,
                                                   "how many turning points are held"),
                                     history_field("turning_direction", &TurningPoints::direction, HistoryTransform::scalar,
                                                   "+-1, the direction of the branch from the newest turning point")});
  }
  static double critical_time_step(const Parameters&, double radius, double mass, const Material& m) {
    return rayleigh_time_step(radius, mass, m);
  }

  explicit MindlinDeresiewiczLaw(const Parameters& p) : p_(p), damping_(hertz_damping_coefficient(p.restitution)) {}
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    const std::array<double, 2> lengths{dot(h.spring, h.spring), dot(h.axis, h.axis)};
    h.spring = rotate_about(h.spring, k.normal, k.twist);
    h.axis = rotate_about(h.axis, k.normal, k.twist);
    double redo = 0.0;
    return projected_mindlin_turned<true>(k, pair, damping_, p_.friction_bound, h, static_cast<TurningPoints&>(h), lengths, redo);
  }
  // The common step once the engine's vectorised pass has turned the spring and the axis with the
  // pair's twist (`lengths`: their squared lengths before): branch-free; `redo` = 1 flags a lane
  // that `evaluate` must do again.
  [[gnu::always_inline]] ContactResult evaluate_turned(const ContactKinematics& k, const PairProperties& pair, History& h,
                                                       const std::array<double, 2>& lengths, double& redo) const {
    return projected_mindlin_turned<false>(k, pair, damping_, p_.friction_bound, h, static_cast<TurningPoints&>(h), lengths,
                                           redo);
  }
  double stored_tangential_energy(const History& h) const { return h.stored_energy(); }
  Energy elastic_energy(double overlap, const PairProperties& pair, const History& h) const {
    if (overlap <= 0.0) return {};
    return {hertz::normal_energy(pair.young, pair.radius, overlap), h.stored_energy()};
  }

 private:
  Parameters p_;
  double damping_;
};

}  // namespace granite::contact
