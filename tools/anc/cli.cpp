// SPDX-License-Identifier: Apache-2.0
// The `anc` command line: registers every subcommand and maps errors to exit
// statuses (2 = usage, 1 = anything else, each reported as one line).
#include <cstdio>
#include <exception>
#include <string_view>

#include "commands.hpp"

namespace anc::cli {

int run(int argc, char** argv) {
  CLI::App app{"anc: diffusion multi-rate LMS active noise control over acoustic sensor networks"};
  app.require_subcommand(1);
  app.set_version_flag("--version", version_text,
                       "Print the version, git revision, kernels and linked libraries, and exit");
  add_demo(app);
  add_experiment(app);
  add_devices(app);
  add_live(app);
  add_identify(app);
  add_plant(app);
  add_process(app);
  add_bench(app);
  add_node(app);
  add_cluster(app);
  add_keygen(app);
  // The bash completion script (the build writes it; not in the help).
  if (argc == 2 && std::string_view(argv[1]) == "--bash-completion") {
    std::fputs(bash_completion(app).c_str(), stdout);
    return 0;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {  // a subcommand's own exit status
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A usage error: one line, like every other error of the tool.
    std::fprintf(stderr, "anc: error: %s (see 'anc --help')\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "anc: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace anc::cli
