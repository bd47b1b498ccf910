#pragma once
// Random polydisperse packing in a periodic cube, reproducible from a seed (Yade's and
// LIGGGHTS' usual recipe): spheres are placed at random without overlap at a low solid
// fraction, then all radii grow together, with a packing friction of the user's choice and
// strong damping, until the target solid fraction or mean stress is reached; the packing then
// relaxes until the unbalanced force ratio is small, and the whole packing is scaled back so the
// radii are the drawn ones. The same seed gives the same packing.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "granite/contact/material.hpp"
#include "granite/engine/setup.hpp"

namespace granite::packing {

struct SizeDistribution {
  // Uniform in [min_radius, max_radius] when `radii` is empty; otherwise the listed radii with
  // their number fractions.
  double min_radius = 0.0, max_radius = 0.0;  // m
  std::vector<double> radii;                  // m
  std::vector<double> fractions;              // sum to 1
};

struct RandomPackingSpec {
  std::size_t count = 1000;
  SizeDistribution sizes;
  std::uint64_t seed = 1;
  double solid_fraction = 0.0;  // target; 0 = use `pressure`
  double pressure = 0.0;        // target mean stress, Pa
  double packing_friction = 0.0;  // friction coefficient while packing
  contact::Material material;   // elastic constants used while packing
  double unbalanced_force = 1e-3;  // relaxation tolerance
  std::int64_t max_steps = 2'000'000;  // to settle at the target; not settled by then is an error
};

struct RandomPacking {
  std::vector<engine::ParticleSetup> particles;  // the drawn radii; positions in the cell below
  engine::CellSetup cell;
  double solid_fraction = 0.0;
  double pressure = 0.0;   // Pa, mean stress at the end of packing
  double coordination = 0.0;
  double growth = 1.0;     // how much the radii grew while packing (the result is scaled back by it)
  std::int64_t steps = 0;
};

// How far a packing has come, in [0, 1], and its step: called every 50 steps while it grows and
// settles, 1 when it is done. The fraction never falls; it is the less advanced of the target
// (the solid fraction grown to, linear from the dilute start; or the mean stress error
// |p - pressure| / pressure falling towards its 2% on a log scale, from 1) and the unbalanced force
// falling towards its tolerance on a log scale from its first value.
using PackingProgress = std::function<void(double fraction, std::int64_t step)>;

RandomPacking random_packing(const RandomPackingSpec& spec, const PackingProgress& progress = {});

// A gas: the spheres placed at random without overlap in a box [0, box) (the first step of the
// random packing, in a box of the case's size), periodic along `periodic`; along the other axes
// every centre lies a radius or more from both faces, so walls at the faces touch no sphere. The
// stages then compress it (walls servoed to a stress, or the cell's stress path), as a sample is
// poured and consolidated. The same seed gives the same gas.
struct GasSpec {
  std::size_t count = 0;
  SizeDistribution sizes;
  std::uint64_t seed = 1;
  std::array<double, 3> box{};  // m
  std::array<bool, 3> periodic{true, true, true};
};
// Random sequential placement jams near a solid fraction of 0.38; well below it, it is quick.
inline constexpr double max_gas_fraction = 0.3;
std::vector<engine::ParticleSetup> gas_packing(const GasSpec& spec);

}  // namespace granite::packing
