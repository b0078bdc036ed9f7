// structural_analysis [--model FILE] [--available SENSORS] [--semantic STATE] [--extensions]
//                     [--json OUT]
// INTERFACES.md "Structural analysis tool". Exit 0 = done, 2 = bad arguments or bad model.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/localiser.hpp"
#include "orchard_localisation/residuals.hpp"
#include "orchard_localisation/structural_analysis.hpp"
#include "orchard_localisation/supervisor.hpp"

#ifndef ORCHARD_DEFAULT_MODEL
#define ORCHARD_DEFAULT_MODEL "config/tractor_model.yaml"
#endif

namespace {

const char* kUsage =
    "usage: structural_analysis [--model FILE] [--available SENSORS] [--semantic STATE] "
    "[--extensions] [--residuals FILE [--supervisor FILE]] [--json OUT]\n"
    "  --model FILE       constraint model (default: $ORCHARD_TRACTOR_MODEL or the shipped\n"
    "                     config/tractor_model.yaml)\n"
    "  --available LIST   comma-separated sensors that are valid (default: all the model's)\n"
    "  --semantic STATE   semantic state whose model variant applies (e.g. headland)\n"
    "  --extensions       include the model's `extension: true` constraints (not in the\n"
    "                     chapter's Table 1, e.g. c7; left out by default)\n"
    "  --residuals FILE   also report the residual file's generators (plans, derived\n"
    "                     signatures with the design faults' responses) and, for every\n"
    "                     sensor set and semantic state, whether the active residuals\n"
    "                     isolate what the structure allows (full model, extensions too;\n"
    "                     the vehicle: the localiser's default parameters)\n"
    "  --supervisor FILE  the automaton whose sensors the residual file uses (default:\n"
    "                     localisation_supervisor.yaml beside the residual file)\n"
    "  --json OUT         write redundancy, mso_sets, isolability_classes, detectable,\n"
    "                     residuals as JSON\n";

int usageError(const std::string& message) {
  std::cerr << "structural_analysis: " << message << "\n" << kUsage;
  return 2;
}

std::vector<std::string> splitCommas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string joined(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::string classes(const std::vector<std::vector<std::string>>& cs) {
  std::string out;
  for (const auto& c : cs) out += (out.empty() ? "{" : " {") + joined(c) + "}";
  return out;
}

void reportResiduals(const orchard_localisation::ConstraintModel& model, const std::string& path,
                     std::string supervisor_path) {
  using namespace orchard_localisation;
  if (supervisor_path.empty()) {
    const auto slash = path.find_last_of('/');
    supervisor_path = (slash == std::string::npos ? std::string() : path.substr(0, slash + 1)) +
                      "localisation_supervisor.yaml";
  }
  const SupervisorModel sup = SupervisorModel::loadFile(supervisor_path);
  ResidualModel rm = ResidualModel::loadFile(path, model, sup.sensors());
  const EquationContext vehicle = vehicleContext(LocaliserConfig());
  rm.deriveSignatures(vehicle);
  std::cout << "\nresiduals: " << path << "\n";
  for (const auto& r : rm.residuals) {
    std::cout << "  " << r.name << " [" << joined(r.constraints) << "] "
              << (r.plan ? "sequential: " + r.plan->describe()
                         : "observer" +
                               std::string(r.design_plan
                                               ? " (design plan: " + r.design_plan->describe() + ")"
                                               : ""))
              << "\n    signature {" << joined(r.signature) << "}; design fault responses";
    for (const auto& [s, x] : r.response) {
      std::ostringstream v;
      v.precision(3);
      v << x;
      std::cout << " " << s << " " << (std::isnan(x) ? "structural" : v.str());
    }
    std::cout << " (detectable from " << r.detectable_response << ")\n";
  }
  std::cout << "fault modes (the residuals each design fault moves; isolation scores a sensor "
               "by its best mode):\n";
  for (const auto& md : rm.modes) {
    std::vector<std::string> moved;
    for (std::size_t j = 0; j < rm.residuals.size(); ++j)
      if (md.residuals[j]) moved.push_back(rm.residuals[j].name);
    std::cout << "  " << md.sensor << " " << md.name << " (rank " << md.rank << "): {"
              << joined(moved) << "}\n";
  }
  // Every sensor set (of the residual file's sensors) in every semantic state.
  std::size_t total = 0, complete = 0;
  std::vector<std::string> incomplete;
  const std::size_t n = rm.sensors.size();
  for (const auto& state : model.semanticStates())
    for (std::size_t mask = 1; mask < (1u << n); ++mask) {
      std::vector<std::string> present;
      for (std::size_t i = 0; i < n; ++i)
        if (mask & (1u << i)) present.push_back(rm.sensors[i]);
      const VariantIsolability v = isolabilityOf(rm, model, present, state);
      ++total;
      if (v.complete) {
        ++complete;
        continue;
      }
      incomplete.push_back(
          state + " {" + joined(present) + "}: structure " + classes(v.structural_classes) +
          ", residuals " + classes(v.residual_classes) +
          (v.undetectable.empty() ? "" : ", unseen {" + joined(v.undetectable) + "}"));
    }
  std::cout << "sensor sets x semantic states where the active residuals isolate what the "
               "structure allows: "
            << complete << " of " << total << "\n";
  for (const auto& line : incomplete) std::cout << "  short: " << line << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  const char* env_model = std::getenv("ORCHARD_TRACTOR_MODEL");
  std::string model_path = env_model && *env_model ? env_model : ORCHARD_DEFAULT_MODEL;
  std::string available_text, semantic, json_path, residuals_path, supervisor_path;
  bool have_available = false, extensions = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    }
    if (arg == "--extensions") {
      extensions = true;
      continue;
    }
    if (arg != "--model" && arg != "--available" && arg != "--semantic" && arg != "--json" &&
        arg != "--residuals" && arg != "--supervisor")
      return usageError("unknown argument '" + arg + "'");
    if (i + 1 >= argc) return usageError(arg + " needs a value");
    const std::string value = argv[++i];
    if (arg == "--model") model_path = value;
    if (arg == "--available") {
      available_text = value;
      have_available = true;
    }
    if (arg == "--semantic") semantic = value;
    if (arg == "--json") json_path = value;
    if (arg == "--residuals") residuals_path = value;
    if (arg == "--supervisor") supervisor_path = value;
  }
  try {
    const auto full = orchard_localisation::ConstraintModel::loadFile(model_path);
    const auto model = extensions ? full : full.withoutExtensions();
    const std::vector<std::string> available =
        have_available ? splitCommas(available_text) : model.sensors();
    const auto variant = model.variant(available, semantic);
    const auto result = orchard_localisation::analyse(variant);
    std::cout << "model: " << model_path << "\navailable sensors:";
    for (const auto& s : available) std::cout << " " << s;
    std::cout << "\nsemantic state: " << (semantic.empty() ? "(none)" : semantic) << "\n"
              << orchard_localisation::summary(result);
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      out << orchard_localisation::toJson(result);
      if (!out) {
        std::cerr << "structural_analysis: cannot write --json " << json_path << "\n";
        return 2;
      }
    }
    if (!residuals_path.empty()) reportResiduals(full, residuals_path, supervisor_path);
  } catch (const orchard_common::DataFileError& e) {
    std::cerr << "structural_analysis: " << e.what() << "\n";
    return 2;
  } catch (const orchard_localisation::ModelVariantError& e) {
    return usageError(e.what());
  }
  return 0;
}
