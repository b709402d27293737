// camhead_web without a daemon: the endpoint and token checks, /api/rig's regions, and the
// server against a stand-in frame loop (a thread polling it), through cpp-httplib's client.
#include "camhead/web/http_server.hpp"
#include "camhead/web/rig_document.hpp"

#include <catch2/catch.hpp>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

using namespace camhead;
using namespace std::chrono_literals;

namespace {

std::filesystem::path scratch(const std::string& name)
{
    auto dir = std::filesystem::temp_directory_path() / ("camhead-web-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir / name;
}

std::string writeFile(const std::string& name, const std::string& text, mode_t mode)
{
    const auto path = scratch(name);
    std::ofstream(path) << text;
    ::chmod(path.c_str(), mode);
    return path.string();
}

image::Image8 picture(int w, int h, std::uint8_t level)
{
    image::Image8 img{w, h, 3, {}};
    img.samples.assign(std::size_t(w) * std::size_t(h) * 3, level);
    return img;
}

const std::string kToken = "0123456789abcdef0123";

// A server whose handler echoes the command, polled by a thread as the frame loop would,
// with frames published every 20 ms while `publishing` is set.
struct Head {
    std::unique_ptr<web::Server> server;
    std::atomic<bool> polling{true}, publishing{true}, running{true};
    std::atomic<int> handled{0};
    std::thread loop;

    explicit Head(web::ServerOptions options = {})
    {
        options.endpoint = {"127.0.0.1", 0};
        if (options.token.empty())
            options.token = kToken;
        options.writeCommands = {"set", "reg.write"};
        auto started = web::Server::start(options, [this](const std::string& cmd, const web::Json& request) -> Result<web::Json> {
            ++handled;
            if (cmd == "boom")
                throw std::runtime_error("handler threw");
            if (cmd == "nope")
                return fail(Errc::invalid_argument, "unknown cmd 'nope'");
            return web::Json{{"echo", cmd}, {"keys", request.size()}};
        });
        REQUIRE(started);
        server = std::move(*started);
        loop = std::thread([this] {
            std::uint64_t frame = 0;
            while (running) {
                if (polling)
                    server->poll();
                if (publishing) {
                    ++frame;
                    server->publishFrame(picture(64, 32, std::uint8_t(frame * 7)), frame);
                    server->publishEvent({{"frame", frame}});
                }
                std::this_thread::sleep_for(20ms);
            }
        });
    }
    ~Head()
    {
        running = false;
        loop.join();
    }
    httplib::Client client() const
    {
        httplib::Client c("127.0.0.1", server->port());
        c.set_read_timeout(10, 0);
        return c;
    }
};

} // namespace

TEST_CASE("--http ADDR:PORT is checked")
{
    auto e = web::parseEndpoint("127.0.0.1:8080");
    REQUIRE(e);
    CHECK(e->address == "127.0.0.1");
    CHECK(e->port == 8080);
    CHECK(web::parseEndpoint("localhost:0")->address == "127.0.0.1");
    CHECK(web::parseEndpoint("0.0.0.0:65535")->port == 65535);
    for (const char* bad : {"", "8080", ":8080", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:80x",
                            "example:80", "300.1.1.1:80", "127.0.0.1:999999999999"}) {
        INFO(bad);
        CHECK_FALSE(web::parseEndpoint(bad));
    }
}

TEST_CASE("the write token file must be private and plausible")
{
    CHECK(web::readToken(writeFile("good", kToken + "\nignored\n", 0600)).value() == kToken);
    CHECK(web::readToken(writeFile("crlf", kToken + "\r\n", 0400)).value() == kToken);
    const auto open = web::readToken(writeFile("open", kToken + "\n", 0644));
    REQUIRE_FALSE(open);
    CHECK_THAT(open.error().message(), Catch::Contains("chmod 600"));
    CHECK_FALSE(web::readToken(writeFile("short", "abc\n", 0600)));
    CHECK_FALSE(web::readToken(writeFile("spaces", "0123456789 abcdef0123\n", 0600)));
    CHECK_FALSE(web::readToken(scratch("missing").string()));
    CHECK_FALSE(web::readToken(scratch("").string())); // a directory
}

TEST_CASE("/api/rig: each camera's strongest region, wrapping around the seam")
{
    lut::Lut lut;
    lut.grid = lut::GridParams{lut::GridType::equirect, 16, 8, -3.14159265, 3.14159265, -1.5707963, 1.5707963};
    lut.k = 1;
    lut.cameras = {{"a", 100, 100, 0}, {"b", 100, 100, 0}, {"c", 100, 100, 0}};
    lut.entries.assign(lut.pixelCount(), lut::Contribution{}.pack()); // empty
    for (int v = 2; v < 6; ++v)
        for (int u = 0; u < 16; ++u) {
            lut::Contribution c;
            c.camera = (u >= 14 || u <= 1) ? 0 : 1; // a: 14, 15, 0, 1 (across the seam); b: 2..13
            c.weight = std::uint16_t(lut::Contribution::kWeightOne);
            lut.entries[std::size_t(v) * 16 + std::size_t(u)] = c.pack();
        }
    calib::Rig rig;
    for (const char* id : {"a", "b", "c", "d"}) {
        calib::Camera cam;
        cam.id = id;
        rig.cameras.push_back(cam);
    }
    rig.cameras[1].rotation = calib::Camera::rotationFromYawPitchRoll(M_PI / 2, 0.25, 0);
    const auto doc = web::rigDocument(rig, lut);
    CHECK(doc["panorama"]["projection"] == "equirectangular");
    CHECK(doc["panorama"]["haov"].get<double>() == Approx(360).margin(1e-3));
    REQUIRE(doc["cameras"].size() == 4);
    const auto& a = doc["cameras"][0]["region"];
    CHECK(a["x0"] == 14);
    CHECK(a["x1"] == 1); // wraps
    CHECK(a["y0"] == 2);
    CHECK(a["y1"] == 5);
    CHECK(doc["cameras"][1]["region"]["x0"] == 2);
    CHECK(doc["cameras"][1]["region"]["x1"] == 13);
    CHECK(doc["cameras"][1]["yaw_deg"].get<double>() == Approx(90).margin(1e-6));
    CHECK(doc["cameras"][1]["pitch_deg"].get<double>() > 0);
    CHECK(doc["cameras"][2]["region"].is_null()); // in the LUT, contributes nothing
    CHECK(doc["cameras"][3]["region"].is_null()); // not in the LUT (down)
}

TEST_CASE("the API answers through the frame loop with the control socket's replies", "[socket]")
{
    Head head;
    auto c = head.client();
    auto status = c.Get("/api/status");
    REQUIRE(status);
    CHECK(status->status == 200);
    const auto body = web::Json::parse(status->body);
    CHECK(body["ok"] == true);
    CHECK(body["echo"] == "status");
    CHECK(status->get_header_value("Cache-Control") == "no-store");

    auto command = c.Post("/api/command", R"({"cmd":"stats","id":7})", "application/json");
    REQUIRE(command);
    CHECK(command->status == 200);
    CHECK(web::Json::parse(command->body)["id"] == 7);

    for (const auto& [text, expect] : std::vector<std::pair<std::string, std::string>>{
             {"not json", "request"}, {R"({"cmd":"nope"})", "unknown cmd"}, {R"({"cmd":"boom"})", "handler threw"},
             {"\xff\xfe", "request"}, {R"({"cmd":"status","x":1e999})", "request"}, {"[1]", "not an object"}}) {
        auto res = c.Post("/api/command", text, "application/json");
        REQUIRE(res);
        INFO(text << " -> " << res->body);
        CHECK(res->status == 400);
        const auto reply = web::Json::parse(res->body);
        CHECK(reply["ok"] == false);
        CHECK_THAT(reply["error"].get<std::string>(), Catch::Contains(expect));
    }
    auto big = c.Post("/api/command", std::string(100000, ' '), "application/json");
    REQUIRE(big);
    CHECK(big->status == 413);
    auto missing = c.Get("/no/such/page");
    REQUIRE(missing);
    CHECK(missing->status == 404);
    CHECK(web::Json::parse(missing->body)["ok"] == false);
    auto rebound = c.Get("/api/status", {{"Host", "attacker.example:80"}});
    REQUIRE(rebound);
    CHECK(rebound->status == 421);
    auto page = c.Get("/");
    REQUIRE(page);
    CHECK(page->status == 200);
    CHECK_THAT(page->get_header_value("Content-Type"), Catch::StartsWith("text/html"));
    CHECK_THAT(page->body, Catch::Contains("/vendor/pannellum.js"));
    auto viewer = c.Get("/vendor/pannellum.js");
    REQUIRE(viewer);
    CHECK(viewer->status == 200);
    CHECK(viewer->body.size() > 10000);
}

TEST_CASE("writes need the token: 401 without, 403 with a wrong one", "[socket]")
{
    Head head;
    auto c = head.client();
    const int before = head.handled;
    auto none = c.Post("/api/set", R"({"blend":"nearest"})", "application/json");
    REQUIRE(none);
    CHECK(none->status == 401);
    CHECK(none->has_header("WWW-Authenticate"));
    auto wrong = c.Post("/api/set", {{"Authorization", "Bearer " + std::string(20, 'x')}}, R"({"blend":"nearest"})",
                        "application/json");
    REQUIRE(wrong);
    CHECK(wrong->status == 403);
    auto viaCommand = c.Post("/api/command", R"({"cmd":"reg.write","instance":"sysid","offset":0,"value":1})",
                             "application/json");
    REQUIRE(viaCommand);
    CHECK(viaCommand->status == 401);
    CHECK(head.handled == before); // nothing reached the handler
    auto right = c.Post("/api/set", {{"Authorization", "Bearer " + kToken}}, R"({"blend":"nearest"})", "application/json");
    REQUIRE(right);
    CHECK(right->status == 200);
    CHECK(web::Json::parse(right->body)["echo"] == "set");
    CHECK(head.server->counters().writesRefused == 3);
    auto notObject = c.Post("/api/set", {{"Authorization", "Bearer " + kToken}}, "[]", "application/json");
    REQUIRE(notObject);
    CHECK(notObject->status == 400);
}

TEST_CASE("a stalled frame loop is a 503, not a hung client; after finish() every request is refused", "[socket]")
{
    web::ServerOptions options;
    options.answerTimeout = 300ms;
    Head head(options);
    head.polling = false;
    auto c = head.client();
    auto res = c.Get("/api/status");
    REQUIRE(res);
    CHECK(res->status == 503);
    head.server->finish();
    auto after = c.Get("/api/stats");
    REQUIRE(after);
    CHECK(after->status == 503);
}

TEST_CASE("/snapshot.jpg and /stream.mjpeg serve the published frames; the stream count is capped", "[socket]")
{
    web::ServerOptions options;
    options.maxStreams = 1;
    options.streamFps = 50;
    Head head(options);
    auto c = head.client();
    auto snap = c.Get("/snapshot.jpg");
    REQUIRE(snap);
    CHECK(snap->status == 200);
    REQUIRE(snap->body.size() > 100);
    CHECK(std::uint8_t(snap->body[0]) == 0xff);
    CHECK(std::uint8_t(snap->body[1]) == 0xd8);
    CHECK(std::stoull(snap->get_header_value("X-Frame")) > 0);

    std::string received;
    std::atomic<bool> streaming{true};
    std::thread viewer([&] {
        auto v = head.client();
        v.Get("/stream.mjpeg", [&](const char* data, std::size_t n) {
            received.append(data, n);
            std::size_t parts = 0;
            for (std::size_t at = 0; (at = received.find("--camheadframe\r\n", at)) != std::string::npos; ++at)
                ++parts;
            return parts < 4; // three whole parts and the start of a fourth
        });
        streaming = false;
    });
    // While it streams, a second stream is refused.
    for (int i = 0; i < 100 && head.server->counters().viewers == 0; ++i)
        std::this_thread::sleep_for(20ms);
    auto second = c.Get("/events");
    REQUIRE(second);
    CHECK(second->status == 503);
    viewer.join();
    CHECK_THAT(received, Catch::Contains("Content-Type: image/jpeg"));
    CHECK(head.server->counters().framesSent >= 3);
    for (int i = 0; i < 100 && head.server->counters().viewers != 0; ++i)
        std::this_thread::sleep_for(20ms);
    CHECK(head.server->counters().viewers == 0); // a gone viewer frees its place

    std::string events;
    auto e = head.client();
    e.Get("/events", [&](const char* data, std::size_t n) {
        events.append(data, n);
        return events.find("event: frame", events.find("event: frame") + 1) == std::string::npos;
    });
    CHECK_THAT(events, Catch::Contains("data: {\"frame\":"));
}

TEST_CASE("nobody watching: published frames are not copied or encoded", "[socket]")
{
    Head head;
    std::this_thread::sleep_for(200ms);
    CHECK(head.server->counters().framesEncoded == 0);
    CHECK_FALSE(head.server->wantsFrame());
}

TEST_CASE("hostile requests: chunked bodies are capped, the reply's own ok decides, Host is parsed strictly", "[socket]")
{
    Head head;
    auto c = head.client();
    // A chunked body over 64 KiB (set_payload_max_length alone sees only Content-Length): 413, or
    // the connection closed under a client still sending (slow builds); never the handler.
    const int handledBefore = head.handled;
    std::size_t sent = 0;
    auto chunked = c.Post(
        "/api/command",
        [&](std::size_t, httplib::DataSink& sink) {
            const std::string piece(16384, ' ');
            if (sent >= 200000) {
                sink.done();
                return true;
            }
            sent += piece.size();
            return sink.write(piece.data(), piece.size());
        },
        "application/json");
    if (chunked)
        CHECK(chunked->status == 413);
    CHECK(head.handled == handledBefore);
    c.stop(); // a fresh connection for the rest
    // An echoed id that says ok does not make a refusal a 200.
    auto echoed = c.Post("/api/command", R"({"cmd":"nope","id":{"ok":true}})", "application/json");
    REQUIRE(echoed);
    CHECK(echoed->status == 400);
    // Bytes after a NUL are not ignored.
    auto nul = c.Post("/api/command", std::string("{\"cmd\":\"status\"}\0x", 18), "application/json");
    REQUIRE(nul);
    CHECK(nul->status == 400);
    // The scheme is case-insensitive; the refusal says the token is wrong.
    auto lower = c.Post("/api/set", {{"Authorization", "bearer " + kToken}}, R"({"blend":"nearest"})", "application/json");
    REQUIRE(lower);
    CHECK(lower->status == 200);
    auto wrong = c.Post("/api/set", {{"Authorization", "Bearer nope-nope-nope-nope"}}, "{}", "application/json");
    REQUIRE(wrong);
    CHECK_THAT(web::Json::parse(wrong->body)["error"].get<std::string>(), Catch::Contains("not 'Bearer"));
    const std::string port = std::to_string(head.server->port());
    for (const auto& [host, status] : std::vector<std::pair<std::string, int>>{
             {"LOCALHOST:" + port, 200}, {"127.0.0.1", 200}, {"127.0.0.1:" + port + ", evil.example", 421},
             {"127.0.0.1:", 421}, {"localhost.:" + port, 421}, {"127.0.0.2:" + port, 421}}) {
        INFO(host);
        auto res = c.Get("/api/status", {{"Host", host}});
        REQUIRE(res);
        CHECK(res->status == status);
    }
    httplib::Headers many;
    for (int i = 0; i < 100; ++i)
        many.emplace("X-Filler-" + std::to_string(i), "1");
    auto crowded = c.Get("/api/status", many);
    REQUIRE(crowded);
    CHECK(crowded->status == 431);
}

TEST_CASE("stopping does not wait for a client that trickles its request", "[socket]")
{
    auto head = std::make_unique<Head>();
    const int port = head->server->port();
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(fd >= 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(std::uint16_t(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0);
    std::atomic<bool> trickling{true};
    std::thread slow([&] {
        const std::string start = "GET /api/status HTTP/1.1\r\n";
        (void)!::send(fd, start.data(), start.size(), MSG_NOSIGNAL);
        for (int i = 0; trickling && i < 600; ++i) { // a header line every 100 ms, for up to a minute
            (void)!::send(fd, "X-A: b\r\n", 8, MSG_NOSIGNAL);
            std::this_thread::sleep_for(100ms);
        }
    });
    std::this_thread::sleep_for(300ms);
    const auto before = std::chrono::steady_clock::now();
    head.reset(); // joins the pool
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
    trickling = false;
    slow.join();
    ::close(fd);
    CHECK(seconds < 20.0); // it used to wait as long as the client kept sending (a minute here)
}
