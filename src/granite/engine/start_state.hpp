#pragma once
// A run's state as another case starts from it ([packing] kind = "file", docs/case-file.md): the
// particles in their store order with their ids, the periodic cell with its velocity gradient, the
// clock, and the engine's lists with the contact histories. `granite run` writes it at the end of
// every run (DIR/state.bin, docs/output.md), and a checkpoint begins with the same section, so a
// case may start from either.
// A case that starts from it keeps the particles (positions, velocities, spins, radii, materials
// and the forces of the last evaluation) and the cell; its own materials give the masses, and its
// own law, integration settings and stages take over. With the same law and walls the contacts
// keep their histories and the lists go on as they were: the case continues the saved run bit for
// bit where its settings are the saved run's. Strains, the energy ledger and the affine departures
// count from the start; with the contacts, the energy balance's reference is the energy the saved
// run's balance held, so the balance error goes on from the saved run's (a reference measured
// afresh would take the kinetic energy half a step off the elastic one, an error of its own
// mid-impact); without them, the first step measures it, for the elastic energy of another law.
#include <cstdint>
#include <string>
#include <vector>

#include "granite/core/binary.hpp"
#include "granite/engine/world.hpp"

namespace granite::engine {

class Simulation;

// What the section says about the run it came from, ahead of the state itself.
struct StartHeader {
  std::string law;                 // what the saved run's contacts follow (contact_history_kind)
  std::vector<std::string> walls;  // its walls' names, in order
  std::uint32_t materials = 0;     // how many materials it had
};

struct StartState {
  StartHeader header;
  ParticleStore particles;  // in the saved store order; ids are the saved run's
  SavedWorld world;
  bool energy_set = false;  // the saved run had measured its energy reference
  std::string lists;        // the engine's lists, criteria and histories (Engine::save)
};

// The section: the header, then Simulation::save (save_on_root: every rank of an MPI run calls
// it, and rank 0's `out` holds the section).
void write_start_state(const Simulation& sim, BinaryWriter& out);
StartHeader read_start_header(BinaryReader& in);
// The whole section; what follows it in the reader (a checkpoint's run state) is left unread.
StartState read_start_state(BinaryReader& in);

// The saved particles as a case lists them, by id (Simulation puts them back in the saved order),
// and the saved cell with its velocity gradient (a periodic one: only for a state that has one).
std::vector<ParticleSetup> particles_by_id(const StartState& state);
CellSetup cell_of(const StartState& state);

}  // namespace granite::engine
