// camheadd's settings: command-line flags and the --config JSON file (same keys, flags win).
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/exposure/schedule.hpp"
#include "camhead/pipeline/streamer.hpp"

#include <string>
#include <vector>

namespace camhead::app {

struct Options {
    std::string board;
    std::string bspDir;
    std::string scene;
    double sceneYawRate = 0; // --scene-yaw-rate: emulated scene turning, deg/s of virtual time
    std::string emuTruthRig; // --emu-truth-rig: the rig the emulated sensors render through
    long frames = 0;        // -1: until a signal (--frames inf)
    std::vector<std::string> outputs;
    int snapshotEvery = 0;
    std::string ae = "fixed:10000";
    exposure::ControllerConfig hdr; // --hdr, --hdr-ratio (hdr.hdr, hdr.hdrRatio); ae from --ae
    bool flow = false;              // --flow on: flow-filter on the panorama
    bool latAuto = false;           // --lat-range auto: stream.latitudes from the rig at start
    pipeline::StreamConfig stream;
    bool noise = true;
    std::string statsJson;
    std::string tileLink; // --tile-link: the board file's link endpoint overridden
    bool logJson = false;
    std::string control;
    std::string controlGroup;              // --control-group: the socket's group (name or number)
    bool controlAllowWrite = false;        // --control-allow-write: set, reg.write, snapshot answered
    std::vector<unsigned> controlWriteUids; // --control-write-uid: only these peers may write
    double controlIdleTimeout = 30;        // --control-idle-timeout S: idle clients closed (0: never)
    std::string snapshotDir;               // --snapshot-dir: where "snapshot" writes (relative names)
    std::string http;          // --http ADDR:PORT: the web page and HTTP API (off when empty)
    std::string httpTokenFile; // --http-token-file: the credential HTTP writes need
    double httpFps = 5;        // --http-fps: /stream.mjpeg at most this often
    bool httpFpsSet = false;
    std::vector<std::string> injects;
    std::string lutCache;   // empty: <build dir>/lut-cache next to the binary's tree
    bool noLutCache = false;
    bool help = false;
    bool version = false;
};

// Exit codes (also in --help and the README).
enum ExitCode : int {
    exitOk = 0,
    exitFailed = 1,       // refused or failed (bring-up or streaming error)
    exitUsage = 2,        // bad flags, config file or board file (before bring-up)
    exitDegraded = 3,     // some sensors down (at probe or mid-stream), streamed with the rest
    exitStopped = 4,      // stopped by SIGINT/SIGTERM, sensors left in standby
    exitDesignMismatch = 5, // the PL design is not the one the board names
};

// Parses argv (and the --config file it names, applied first). Errors name
// the flag or the file and key.
Result<Options> parseOptions(int argc, char** argv);

// `platformOutputs`: usage lines of the output kinds registered only once a platform is open.
void printUsage(FILE* out, const std::vector<std::string>& platformOutputs = {});

} // namespace camhead::app
