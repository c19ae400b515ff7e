// SPDX-License-Identifier: Apache-2.0
// `anc keygen`: CURVE key pairs for networked nodes (transport.curve_*).
//   anc keygen --out DIR --nodes N   DIR/node<k>.secret for k = 0 … N − 1
//                                    and DIR/public.keys (line k: node k)
//   anc keygen --out DIR --node K    DIR/node<K>.secret and DIR/node<K>.public
//                                    (one board's pair; collect the public
//                                    lines into public.keys in node order)
// Secret key files are created with mode 0600; existing files are never
// overwritten. Prints the [transport] lines that use the keys.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "anc/net/transport.hpp"
#include "commands.hpp"

namespace anc::cli {
namespace {

namespace fs = std::filesystem;

struct KeygenOptions {
  std::string out;
  std::size_t nodes = 0;
  long node = -1;
};

/// Creates `path` with `mode` and writes `text`; refuses an existing file.
void write_new(const fs::path& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, mode);
  if (fd < 0)
    throw std::runtime_error(
        path.string() + ": " +
        (errno == EEXIST ? std::string("exists; keygen never overwrites a key") : std::string(std::strerror(errno))));
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (::close(fd) != 0 || !ok) throw std::runtime_error(path.string() + ": cannot write");
}

int run_keygen(const KeygenOptions& o) {
  if ((o.nodes == 0) == (o.node < 0)) throw std::runtime_error("anc keygen: give --nodes N or --node K");
  fs::create_directories(o.out);
  const fs::path dir(o.out);
  const std::size_t first = o.node < 0 ? 0 : static_cast<std::size_t>(o.node);
  const std::size_t count = o.node < 0 ? o.nodes : 1;
  std::vector<net::CurveKeyPair> pairs;
  for (std::size_t i = 0; i < count; ++i) pairs.push_back(net::curve_keypair());
  // The public file first: a refused one leaves no secret behind.
  std::string pub;
  for (const auto& p : pairs) pub += p.public_key + "\n";
  const fs::path pub_file = o.node < 0 ? dir / "public.keys" : dir / ("node" + std::to_string(first) + ".public");
  write_new(pub_file, pub, 0644);
  for (std::size_t i = 0; i < count; ++i)
    write_new(dir / ("node" + std::to_string(first + i) + ".secret"), pairs[i].secret_key + "\n", 0600);
  std::printf("anc keygen: %zu key pair(s) in %s\n", count, o.out.c_str());
  if (o.node < 0) {
    std::printf("[transport]\ncurve_secret_key = \"%s\"\ncurve_public_keys = \"%s\"\n",
                (dir / "node{node}.secret").c_str(), pub_file.c_str());
  } else {
    std::printf("public key of node %zu (line %zu of the public key file): %s\n", first, first,
                pairs[0].public_key.c_str());
  }
  return 0;
}

}  // namespace

void add_keygen(CLI::App& app) {
  auto o = std::make_shared<KeygenOptions>();
  CLI::App* sub = app.add_subcommand("keygen", "CURVE key pairs for networked nodes (transport.curve_*)");
  sub->add_option("--out", o->out, "Directory for the key files (created if missing)")->required();
  auto* nodes =
      sub->add_option("--nodes", o->nodes, "Key pairs for nodes 0..N-1, and public.keys")->check(CLI::Range(1, 4096));
  sub->add_option("--node", o->node, "One key pair, for node K")->check(CLI::Range(0, 4095))->excludes(nodes);
  sub->callback([o] {
    const int rc = run_keygen(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace anc::cli
