// SPDX-License-Identifier: Apache-2.0
// The transport of a networked node (SPEC §13): moves a NodeEngine's
// estimates (anc/engine/exchange.hpp) to and from its neighbours on a
// network thread of its own, so that no socket call runs on the
// processing thread.
//
// ZeroMQ (make_zmq_transport): each node binds one PULL socket on its
// endpoint and connects one PUSH socket to every neighbour's. Messages are
// the wire format of wire.hpp; every malformed one is counted by class and
// dropped. Start-up barrier: a node sends hello (with the hash of the shared
// configuration) and starts when it has heard hello from every neighbour;
// a different hash is an error naming both nodes. Hello doubles as the
// heartbeat (every heartbeat_ms). A neighbour silent (no message of any
// kind) for timeout_ms while this node waits for it is lost (lockstep).
// A full send queue (ZMQ_SNDHWM) is counted, never silent.
//
// CURVE (transport.curve_secret_key, curve_public_keys): the PULL socket is
// a CURVE server that admits, through a ZAP handler of the transport's own
// (inproc://zeromq.zap.01), only the public keys of this node's neighbours,
// and tags each connection with the neighbour's index; an estimate or hello
// whose sender is not the node its key belongs to is rejected
// (unknown_sender). Every PUSH socket is a CURVE client with this node's
// key pair and the neighbour's public key. Refused handshakes are counted
// (auth_denied).
//
// Threads: start(), wait_step(), notify() and finish() are called from the
// processing thread, between blocks, never from inside process(). With
// sync = "latest" a network thread of the transport's own does the socket
// work, so nothing ever waits; with "lockstep", where the processing thread
// waits between blocks anyway, wait_step() and notify() do it on that
// thread (no thread hop per message; blocking in zmq_poll, no busy loop).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "anc/engine/node.hpp"
#include "anc/io/config.hpp"
#include "anc/net/wire.hpp"

namespace anc::net {

struct LinkStats {
  std::uint32_t node = 0;
  std::uint64_t sent = 0;       // estimates handed to the socket
  std::uint64_t send_full = 0;  // estimates not sent: the send queue was full
  std::uint64_t dropped = 0;    // estimates dropped by fault injection (transport.drop)
  std::uint64_t received = 0;   // valid estimates from this neighbour
  bool lost = false;
  std::uint64_t lost_at_step = 0;
};

struct TransportStats {
  std::vector<LinkStats> links;   // one per neighbour (in or out), ascending
  RejectCounts rejected;          // malformed or foreign messages, by class
  std::uint64_t inbox_full = 0;   // valid estimates dropped: the node was not collecting
  std::uint64_t outbox_full = 0;  // own estimates not queued for sending: every outgoing slot in flight
  std::uint64_t late = 0;         // estimates that arrived too late for their combine
  std::uint64_t auth_denied = 0;  // CURVE handshakes refused: a key that is no neighbour's
};

/// Whether this libzmq supports CURVE (zmq_has("curve")).
bool curve_available();
/// A new CURVE key pair, Z85 text (40 characters each). Throws
/// std::runtime_error when libzmq lacks CURVE.
struct CurveKeyPair {
  std::string public_key, secret_key;
};
CurveKeyPair curve_keypair();
/// The public key (Z85) of a secret key (Z85); throws on a malformed key.
std::string curve_public_key(const std::string& secret_z85);
/// Reads a key file: its first line, trimmed, 40 Z85 characters. Throws
/// naming the file.
std::string read_key_file(const std::string& path);
/// Reads a public key file: one key per line for nodes 0 … nodes − 1
/// (blank lines and lines starting with # skipped). Throws naming the file
/// and line.
std::vector<std::string> read_public_keys(const std::string& path, std::size_t nodes);

/// Called with one line for the log (stderr in the tools).
using LogFn = std::function<void(const std::string&)>;

template <class T>
class Transport {
 public:
  virtual ~Transport() = default;
  /// Binds, connects, starts the network thread and runs the start-up
  /// barrier (up to `timeout_ms` × 10 for every neighbour to say hello).
  /// Throws std::runtime_error naming the node and the endpoint.
  virtual void start() = 0;
  /// Wakes the network thread: estimates are waiting in the exchange.
  virtual void notify() = 0;
  /// Lockstep: blocks until every live neighbour's estimate of `step` is
  /// held by the node, marking those silent for timeout_ms lost. Returns
  /// the number of neighbours lost in this call.
  virtual std::size_t wait_step(std::uint64_t step) = 0;
  /// Sends what is queued, says goodbye (unless `abrupt`) and stops.
  virtual void finish(bool abrupt = false) = 0;
  virtual TransportStats stats() const = 0;
};

/// The ZeroMQ transport of `node`, with the settings of the shared
/// configuration (endpoints, timeouts, fault injection) and its hash.
template <class T>
std::unique_ptr<Transport<T>> make_zmq_transport(NodeEngine<T>& node, const io::TransportSettings& settings,
                                                 std::uint64_t config_hash, LogFn log);

}  // namespace anc::net
