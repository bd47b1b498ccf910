#pragma once
// The one list of Granite's contact laws. Each law describes itself in its own header (name,
// parameters, history fields, critical time step: law_schema.hpp); the engine's law registry
// (engine/law_registry.hpp) makes one entry of each, and the case reader, the run summary, the
// checkpoint, the typed tests and the `[law]` table of docs/case-file.md all work from there.
// Adding a law: its header in this folder, and one entry in BuiltinLaws.
#include <tuple>

#include "granite/contact/hertz_mindlin.hpp"
#include "granite/contact/linear.hpp"
#include "granite/contact/mindlin.hpp"
#include "granite/contact/mindlin_deresiewicz.hpp"
#include "granite/contact/mindlin_mdr.hpp"

namespace granite::contact {

using BuiltinLaws = std::tuple<LinearLaw, HertzMindlinLaw, MindlinLaw, MindlinDeresiewiczLaw, MindlinMdrLaw>;

}  // namespace granite::contact
