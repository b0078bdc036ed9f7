// structural_analysis [--model FILE] [--available SENSORS] [--semantic STATE] [--extensions]
//                     [--json OUT]
// INTERFACES.md "Structural analysis tool". Exit 0 = done, 2 = bad arguments or bad model.
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/structural_analysis.hpp"

#ifndef ORCHARD_DEFAULT_MODEL
#define ORCHARD_DEFAULT_MODEL "config/tractor_model.yaml"
#endif

namespace {

const char* kUsage =
    "usage: structural_analysis [--model FILE] [--available SENSORS] [--semantic STATE] "
    "[--extensions] [--json OUT]\n"
    "  --model FILE       constraint model (default: $ORCHARD_TRACTOR_MODEL or the shipped\n"
    "                     config/tractor_model.yaml)\n"
    "  --available LIST   comma-separated sensors that are valid (default: all the model's)\n"
    "  --semantic STATE   semantic state whose model variant applies (e.g. headland)\n"
    "  --extensions       include the model's `extension: true` constraints (not in the\n"
    "                     chapter's Table 1, e.g. c7; left out by default)\n"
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

}  // namespace

int main(int argc, char** argv) {
  const char* env_model = std::getenv("ORCHARD_TRACTOR_MODEL");
  std::string model_path = env_model && *env_model ? env_model : ORCHARD_DEFAULT_MODEL;
  std::string available_text, semantic, json_path;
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
    if (arg != "--model" && arg != "--available" && arg != "--semantic" && arg != "--json")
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
  } catch (const orchard_common::DataFileError& e) {
    std::cerr << "structural_analysis: " << e.what() << "\n";
    return 2;
  } catch (const orchard_localisation::ModelVariantError& e) {
    return usageError(e.what());
  }
  return 0;
}
