// SPDX-License-Identifier: Apache-2.0
// Subcommands of the `anc` tool. Each registers itself on the CLI11 app and
// runs when selected; errors are reported as one line on stderr.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace anc::cli {

/// Parses argv, runs the chosen subcommand and returns the exit status.
int run(int argc, char** argv);
/// The text of `anc --version`: version, git revision, kernels, libraries.
std::string version_text();
/// The bash completion script for `app` (anc --bash-completion).
std::string bash_completion(const CLI::App& app);

void add_demo(CLI::App& app);
void add_experiment(CLI::App& app);
void add_devices(CLI::App& app);
void add_live(CLI::App& app);
void add_identify(CLI::App& app);
void add_plant(CLI::App& app);
void add_process(CLI::App& app);
void add_bench(CLI::App& app);
void add_node(CLI::App& app);
void add_cluster(CLI::App& app);
void add_keygen(CLI::App& app);

}  // namespace anc::cli
