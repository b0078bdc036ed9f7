// The smallest valid rules file (every combination halts at 1 m/s, `lost` stops), for tests
// of the optional blocks appended to it.
#pragma once

namespace orchard_mission_test {

constexpr const char* kMinimalRules = R"(table:
  - {semantic: all, task: all, max_speed: 1.0, obstacle: halt, tools: false, reduced_rpm: false}
localisation_modes:
  lost: {max_speed: 0.0, tools: false, avoid: false, stop: true}
semantic_supervisor:
  inconsistent: {max_speed: treatment, tools: false, avoid: false}
)";

}  // namespace orchard_mission_test
