#pragma once

// glyphcast-soak's clients: viewers that behave as real ones and bad ones do, each living a
// random while and coming back as another, against a live server for a set time. No Beast here
// (SoakClient.cpp holds it); the command line, process sampling and report are SoakMain.cpp's.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace glyphcast::tools {

struct SoakOptions {
    std::string host = "127.0.0.1", port = "8080", target = "/ws", token;
    int clients = 64;
    int width = 640, height = 480;
    double cameraRate = 30;              // updates per second of a moving client
    double minLife = 3, maxLife = 20;    // seconds one client stays before it leaves and comes back
    unsigned seed = 1;
};

// What a client can be for one life (SoakClient.cpp picks one at random each time it connects).
enum class SoakRole {
    Viewer,       // orbits, acknowledges every frame, closes normally
    Switcher,     // a viewer that also switches data set and timestep every second or two
    Prankster,    // a viewer that also sends bad messages: each must be answered with its error
    SlowReader,   // reads a frame, then nothing for 0.5..4 s
    NeverReader,  // sends cameras and never reads; leaves by dropping the socket
    Ghost,        // goes silent after the welcome: neither reads nor writes; then drops
    Dropper,      // a viewer that leaves by resetting the TCP connection, without a close
};
inline constexpr int kSoakRoles = 7;
const char* soakRoleName(SoakRole role);

// Counters shared by every client (any thread).
class SoakTally {
public:
    std::atomic<std::uint64_t> connections{0}, lives[kSoakRoles]{}, frames{0}, bytes{0}, connected{0};

    // An outcome that belongs to the soak: the server answered a bad message with its error, or
    // was full, or closed a socket that broke a rule.
    void expected(const std::string& kind) { add(expected_, kind); }
    // A failure: the server erred on a good message, hung up on a client that did nothing
    // wrong, stalled a reading viewer, or sent something malformed.
    void unexpected(const std::string& kind, const std::string& detail);

    std::map<std::string, std::uint64_t> expectedKinds() const;
    std::map<std::string, std::uint64_t> unexpectedKinds() const;
    std::uint64_t unexpectedTotal() const;
    std::string firstUnexpected() const;

private:
    void add(std::map<std::string, std::uint64_t>& map, const std::string& kind);
    mutable std::mutex mutex_;
    std::map<std::string, std::uint64_t> expected_, unexpected_;
    std::string firstUnexpected_;
};

// Runs `options.clients` clients until `stop()` returns true (polled every 100 ms on the
// calling thread), then lets each leave as its role does and returns when all have, or after
// 15 s.
void runSoak(const SoakOptions& options, SoakTally& tally, const std::function<bool()>& stop);

} // namespace glyphcast::tools
