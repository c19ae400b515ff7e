// SPDX-License-Identifier: Apache-2.0
// anc: active noise control over acoustic sensor networks (DMLMS / FxDMLMS).
#include "commands.hpp"

int main(int argc, char** argv) { return anc::cli::run(argc, argv); }
