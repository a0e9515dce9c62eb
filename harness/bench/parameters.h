// Every parameter of a run in one table: the record's key, the command-line flag, the plan field,
// the default, the one check of its values and the help. The CLI (main.cpp), the sweep plan
// (sweep.cpp), the record (record.cpp) and the schema check (`slcbench parameters`,
// tests/check_parameters.py) all read it. The front end's rows are in parameters.cpp; a backend's
// own rows are beside its code and registered with it (backends/registry.cpp).
#pragma once
#include "parameter.h"

#include <nlohmann/json.hpp>
#include <vector>

namespace slc {

// The front end's rows, then every backend's.
const std::vector<Parameter>& parameters();
const std::vector<Parameter>& frontend_parameters();

// Stores a checked VALUE of P in O.
void apply(RunOptions& o, const Parameter& p, const nlohmann::json& value);
// P's value in O (null: not given), as recorded.
nlohmann::json value_of(const RunOptions& o, const Parameter& p);

// The table itself, for `slcbench parameters` and the schema check.
nlohmann::json parameters_json();

}  // namespace slc
