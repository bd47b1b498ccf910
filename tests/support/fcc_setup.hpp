#pragma once
// A 32-sphere FCC array of the paper's rock in its periodic cell, slightly overlapping, under
// hertz-mindlin with strong local damping and no VTK output: the smallest run with a stress servo.
#include "granite/engine/setup.hpp"
#include "granite/packing/fcc.hpp"
#include "support/contact_harness.hpp"

namespace granite::test {

inline engine::Setup paper_fcc_setup() {
  packing::FccLattice f{{2, 2, 2}, 1e-4, 2e-8, 0};
  engine::Setup s;
  s.materials = {paper_rock()};
  s.law = engine::LawSetup("hertz-mindlin");
  s.particles = packing::fcc_particles(f);
  s.cell = packing::fcc_cell(f);
  s.integration.local_damping = 0.3;
  s.output.vtk = false;
  return s;
}

}  // namespace granite::test
