// anc: active noise control over acoustic sensor networks (DMLMS / FxDMLMS).
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"anc: diffusion multi-rate LMS active noise control over acoustic sensor networks"};
  app.require_subcommand(1);
  anc::cli::add_demo(app);
  anc::cli::add_experiment(app);
  anc::cli::add_devices(app);
  anc::cli::add_live(app);
  anc::cli::add_identify(app);
  anc::cli::add_plant(app);
  anc::cli::add_process(app);
  anc::cli::add_bench(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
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
