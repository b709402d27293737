// camhead-calib: recover a camera response curve (Debevec-Malik) from a bracket of PNG images.
#include "camhead/exposure/response.hpp"
#include "camhead/image/image.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

using namespace camhead;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

const char* const kUsage = R"(usage:
  camhead-calib response --images A.png B.png ... --times T1 T2 ... --out response.json
                         [--lambda L] [--samples N] [--bits 8..12]
    Debevec-Malik response recovery, per channel, hat weights, g(mid) = 0.
    --times are the exposure times of the images in any one unit.
    --bits 8 (default) reads 8-bit PNGs; 9..12 reads 16-bit PNGs holding codes below 2^bits.
exit status: 0 ok, 1 failure, 2 usage
)";

struct UsageError {
    std::string message;
};

double number(const std::string& option, const std::string& text)
{
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(v))
        throw UsageError{option + ": \"" + text + "\" is not a number"};
    return v;
}

Result<exposure::BracketImage> readImage(const std::string& file, int bits, double time)
{
    exposure::BracketImage im;
    im.exposure = time;
    if (bits == 8) {
        auto png = image::readPng8(file);
        if (!png)
            return fail(png.error());
        im.width = png->width;
        im.height = png->height;
        im.channels = png->channels;
        im.codes.assign(png->samples.begin(), png->samples.end());
        return im;
    }
    auto png = image::readPng16(file);
    if (!png)
        return fail(png.error());
    im.width = png->width;
    im.height = png->height;
    im.channels = png->channels;
    im.codes = std::move(png->samples);
    for (auto c : im.codes)
        if (c >> bits)
            return fail(Errc::invalid_argument, file + ": code " + std::to_string(c) +
                                                    " does not fit --bits " + std::to_string(bits));
    return im;
}

int response(int argc, char** argv)
{
    std::vector<std::string> images, times;
    std::string out;
    exposure::ResponseOptions options;
    int bits = 8;
    std::vector<std::string>* list = nullptr;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc)
                throw UsageError{arg + " needs a value"};
            return argv[++i];
        };
        if (arg == "--images") {
            list = &images;
        } else if (arg == "--times") {
            list = &times;
        } else if (arg == "--out") {
            out = value(), list = nullptr;
        } else if (arg == "--lambda") {
            options.lambda = number(arg, value()), list = nullptr;
        } else if (arg == "--samples") {
            options.samples = int(number(arg, value())), list = nullptr;
        } else if (arg == "--bits") {
            const double b = number(arg, value());
            if (b != std::floor(b) || b < 8 || b > 12)
                throw UsageError{"--bits: " + std::string(argv[i]) + " is not 8..12"};
            bits = int(b), list = nullptr;
        } else if (arg.rfind("--", 0) == 0 || !list) {
            throw UsageError{"unexpected argument " + arg};
        } else {
            list->push_back(arg);
        }
    }
    if (images.empty() || out.empty())
        throw UsageError{"--images and --out are required"};
    if (times.size() != images.size())
        throw UsageError{"--times: " + std::to_string(times.size()) + " times for " +
                         std::to_string(images.size()) + " images"};
    options.levels = 1 << bits;
    std::vector<exposure::BracketImage> bracket;
    for (std::size_t i = 0; i < images.size(); ++i) {
        const double t = number("--times", times[i]);
        if (t <= 0)
            throw UsageError{"--times: " + times[i] + " (for " + images[i] + ") is not positive"};
        auto im = readImage(images[i], bits, t);
        if (!im) {
            std::cerr << "camhead-calib: " << im.error().describe() << "\n";
            return kExitFailure;
        }
        bracket.push_back(std::move(*im));
    }
    auto curve = exposure::recoverResponse(bracket, options);
    if (!curve) {
        std::cerr << "camhead-calib: " << curve.error().describe() << "\n";
        return kExitFailure;
    }
    const std::string temp = out + ".tmp";
    {
        std::ofstream file(temp, std::ios::trunc);
        file << exposure::formatResponseJson(*curve);
        if (!file.flush()) {
            std::cerr << "camhead-calib: io: " << temp << ": cannot write\n";
            return kExitFailure;
        }
    }
    if (std::rename(temp.c_str(), out.c_str()) != 0) {
        std::cerr << "camhead-calib: io: cannot rename " << temp << " to " << out << "\n";
        return kExitFailure;
    }
    std::cout << "camhead-calib: response of " << curve->g.size() << " channel(s), "
              << curve->levels << " levels, lambda " << curve->lambda << " from "
              << bracket.size() << " images -> " << out << "\n";
    return kExitOk;
}

} // namespace

int main(int argc, char** argv)
{
    try {
        const std::string command = argc > 1 ? argv[1] : "";
        if (command == "response")
            return response(argc, argv);
        if (command == "--help" || command == "-h") {
            std::cout << kUsage;
            return kExitOk;
        }
        throw UsageError{command.empty() ? "no command" : "unknown command " + command};
    } catch (const UsageError& e) {
        std::cerr << "camhead-calib: " << e.message << "\n" << kUsage;
        return kExitUsage;
    }
}
