#pragma once
// What Simulation asks of the engine of whatever law a run uses. Engine<Law> implements it; the
// law is chosen once, when the engine is made (law_registry.hpp), and every call below is one
// virtual call per step or query, never one per contact.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "granite/core/binary.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::engine {

class EngineInterface {
 public:
  virtual ~EngineInterface() = default;

  virtual std::string_view law_name() const = 0;
  virtual std::int64_t rebuilds() const = 0;
  virtual std::int64_t activations() const = 0;
  virtual std::size_t listed_pairs() const = 0;
  virtual std::size_t active_pairs() const = 0;
  virtual std::size_t blocks() const = 0;
  virtual std::size_t export_slots() const = 0;
  virtual void set_rebuild_every(std::int64_t steps) = 0;
  virtual void set_spatial_sort_interval(std::int64_t steps) = 0;

  // One time step; on a measuring step `sums` collects the contact measurements at time t.
  virtual void step(measure::ContactSums* sums) = 0;
  virtual void save(BinaryWriter& out) const = 0;
  virtual void load(BinaryReader& in) = 0;
};

}  // namespace granite::engine
