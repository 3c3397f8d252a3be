#include <cstdio>
#include <iostream>

#include "app/command.h"

namespace twinlabel::app {
namespace {

void PrintHumanAt(const nlohmann::json& doc, int indent) {
  const std::string pad(static_cast<size_t>(indent) * 2, ' ');
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const nlohmann::json& v = it.value();
    const bool nested = v.is_object() || (v.is_array() && !v.empty() && v.front().is_structured());
    if (nested) {
      std::cout << pad << it.key() << ":\n";
      if (v.is_object()) {
        PrintHumanAt(v, indent + 1);
      } else {
        for (size_t i = 0; i < v.size(); ++i) {
          std::cout << pad << "  [" << i << "]\n";
          if (v[i].is_object()) PrintHumanAt(v[i], indent + 2); else std::cout << pad << "    " << v[i].dump() << "\n";
        }
      }
    } else {
      std::cout << pad << it.key() << ": " << (v.is_string() ? v.get<std::string>() : v.dump()) << "\n";
    }
  }
}

}  // namespace

int Fail(const std::string& message) {
  std::cerr << "twinlabel: " << message << std::endl;
  return kExitFailed;
}

int Fail(const Status& status) { return Fail(status.message()); }

void PrintJson(const nlohmann::json& doc) { std::cout << doc.dump(2) << std::endl; }

void PrintHuman(const nlohmann::json& doc) {
  if (doc.is_object()) PrintHumanAt(doc, 0); else std::cout << doc.dump(2) << "\n";
  std::cout.flush();
}

int NotImplemented(const std::string& command) {
  return Fail("'" + command + "' is not implemented yet");
}

}  // namespace twinlabel::app
