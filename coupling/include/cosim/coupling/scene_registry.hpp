// The registry of every declared scene key, table by table (docs/scene_keys.md is made from it),
// and the --print-keys option of the programs that read scenes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cosim/core/scene_keys.hpp"

namespace cosim::keys {

// Every table of every program, in the order of docs/scene_keys.md; checked (no path twice,
// every key inside its table) on first use.
const std::vector<KeyTable>& registry();

// The whole reference as docs/scene_keys.md holds it (markdown, with the line saying it is
// generated and by which command).
std::string reference_markdown();

// --print-keys FORMAT of `program`: "markdown" or "json" print the tables it reads, "all" the
// whole reference (docs/scene_keys.md). InputError for another format.
void print_keys_of(std::string_view program, std::string_view format);

}  // namespace cosim::keys
