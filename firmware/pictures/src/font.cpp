// The glyph table and the text renderer.
#include "camhead/pictures/font.hpp"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

namespace camhead::pictures {

namespace {

// One glyph per printable ASCII character, rows top to bottom separated by '|', '#' inked.
// Rows 0..6 sit on the baseline; rows 7 and 8 (when given) are the descender.
constexpr std::array<const char*, 95> kAscii{
    ".....|.....|.....|.....|.....|.....|.....",     // ' '
    "..#..|..#..|..#..|..#..|..#..|.....|..#..",     // !
    ".#.#.|.#.#.|.#.#.|.....|.....|.....|.....",     // "
    ".#.#.|.#.#.|#####|.#.#.|#####|.#.#.|.#.#.",     // #
    "..#..|.####|#.#..|.###.|..#.#|####.|..#..",     // $
    "##...|##..#|...#.|..#..|.#...|#..##|...##",     // %
    ".##..|#..#.|#.#..|.#...|#.#.#|#..#.|.##.#",     // &
    "..#..|..#..|..#..|.....|.....|.....|.....",     // '
    "...#.|..#..|.#...|.#...|.#...|..#..|...#.",     // (
    ".#...|..#..|...#.|...#.|...#.|..#..|.#...",     // )
    ".....|..#..|#.#.#|.###.|#.#.#|..#..|.....",     // *
    ".....|..#..|..#..|#####|..#..|..#..|.....",     // +
    ".....|.....|.....|.....|.....|.##..|.##..|..#..|.#...", // ,
    ".....|.....|.....|#####|.....|.....|.....",     // -
    ".....|.....|.....|.....|.....|.##..|.##..",     // .
    ".....|....#|...#.|..#..|.#...|#....|.....",     // /
    ".###.|#...#|#..##|#.#.#|##..#|#...#|.###.",     // 0
    "..#..|.##..|..#..|..#..|..#..|..#..|.###.",     // 1
    ".###.|#...#|....#|...#.|..#..|.#...|#####",     // 2
    "#####|...#.|..#..|...#.|....#|#...#|.###.",     // 3
    "...#.|..##.|.#.#.|#..#.|#####|...#.|...#.",     // 4
    "#####|#....|####.|....#|....#|#...#|.###.",     // 5
    "..##.|.#...|#....|####.|#...#|#...#|.###.",     // 6
    "#####|....#|...#.|..#..|.#...|.#...|.#...",     // 7
    ".###.|#...#|#...#|.###.|#...#|#...#|.###.",     // 8
    ".###.|#...#|#...#|.####|....#|...#.|.##..",     // 9
    ".....|.##..|.##..|.....|.##..|.##..|.....",     // :
    ".....|.##..|.##..|.....|.##..|.##..|..#..|.#...", // ;
    "...#.|..#..|.#...|#....|.#...|..#..|...#.",     // <
    ".....|.....|#####|.....|#####|.....|.....",     // =
    ".#...|..#..|...#.|....#|...#.|..#..|.#...",     // >
    ".###.|#...#|....#|...#.|..#..|.....|..#..",     // ?
    ".###.|#...#|#.###|#.#.#|#.###|#....|.###.",     // @
    ".###.|#...#|#...#|#####|#...#|#...#|#...#",     // A
    "####.|#...#|#...#|####.|#...#|#...#|####.",     // B
    ".###.|#...#|#....|#....|#....|#...#|.###.",     // C
    "###..|#..#.|#...#|#...#|#...#|#..#.|###..",     // D
    "#####|#....|#....|####.|#....|#....|#####",     // E
    "#####|#....|#....|####.|#....|#....|#....",     // F
    ".###.|#...#|#....|#.###|#...#|#...#|.####",     // G
    "#...#|#...#|#...#|#####|#...#|#...#|#...#",     // H
    ".###.|..#..|..#..|..#..|..#..|..#..|.###.",     // I
    "..###|...#.|...#.|...#.|...#.|#..#.|.##..",     // J
    "#...#|#..#.|#.#..|##...|#.#..|#..#.|#...#",     // K
    "#....|#....|#....|#....|#....|#....|#####",     // L
    "#...#|##.##|#.#.#|#.#.#|#...#|#...#|#...#",     // M
    "#...#|#...#|##..#|#.#.#|#..##|#...#|#...#",     // N
    ".###.|#...#|#...#|#...#|#...#|#...#|.###.",     // O
    "####.|#...#|#...#|####.|#....|#....|#....",     // P
    ".###.|#...#|#...#|#...#|#.#.#|#..#.|.##.#",     // Q
    "####.|#...#|#...#|####.|#.#..|#..#.|#...#",     // R
    ".####|#....|#....|.###.|....#|....#|####.",     // S
    "#####|..#..|..#..|..#..|..#..|..#..|..#..",     // T
    "#...#|#...#|#...#|#...#|#...#|#...#|.###.",     // U
    "#...#|#...#|#...#|#...#|#...#|.#.#.|..#..",     // V
    "#...#|#...#|#...#|#.#.#|#.#.#|#.#.#|.#.#.",     // W
    "#...#|#...#|.#.#.|..#..|.#.#.|#...#|#...#",     // X
    "#...#|#...#|.#.#.|..#..|..#..|..#..|..#..",     // Y
    "#####|....#|...#.|..#..|.#...|#....|#####",     // Z
    ".###.|.#...|.#...|.#...|.#...|.#...|.###.",     // [
    ".....|#....|.#...|..#..|...#.|....#|.....",     // backslash
    ".###.|...#.|...#.|...#.|...#.|...#.|.###.",     // ]
    "..#..|.#.#.|#...#|.....|.....|.....|.....",     // ^
    ".....|.....|.....|.....|.....|.....|.....|#####", // _
    ".#...|..#..|.....|.....|.....|.....|.....",     // `
    ".....|.....|.###.|....#|.####|#...#|.####",     // a
    "#....|#....|####.|#...#|#...#|#...#|####.",     // b
    ".....|.....|.####|#....|#....|#....|.####",     // c
    "....#|....#|.####|#...#|#...#|#...#|.####",     // d
    ".....|.....|.###.|#...#|#####|#....|.###.",     // e
    "..##.|.#..#|.#...|###..|.#...|.#...|.#...",     // f
    ".....|.....|.####|#...#|#...#|#...#|.####|....#|.###.", // g
    "#....|#....|####.|#...#|#...#|#...#|#...#",     // h
    "..#..|.....|.##..|..#..|..#..|..#..|.###.",     // i
    "...#.|.....|..##.|...#.|...#.|...#.|...#.|#..#.|.##..", // j
    "#....|#....|#..#.|#.#..|##...|#.#..|#..#.",     // k
    ".##..|..#..|..#..|..#..|..#..|..#..|.###.",     // l
    ".....|.....|##.#.|#.#.#|#.#.#|#.#.#|#.#.#",     // m
    ".....|.....|####.|#...#|#...#|#...#|#...#",     // n
    ".....|.....|.###.|#...#|#...#|#...#|.###.",     // o
    ".....|.....|####.|#...#|#...#|#...#|####.|#....|#....", // p
    ".....|.....|.####|#...#|#...#|#...#|.####|....#|....#", // q
    ".....|.....|#.##.|##..#|#....|#....|#....",     // r
    ".....|.....|.####|#....|.###.|....#|####.",     // s
    ".#...|.#...|###..|.#...|.#...|.#..#|..##.",     // t
    ".....|.....|#...#|#...#|#...#|#..##|.##.#",     // u
    ".....|.....|#...#|#...#|#...#|.#.#.|..#..",     // v
    ".....|.....|#...#|#...#|#.#.#|#.#.#|.#.#.",     // w
    ".....|.....|#...#|.#.#.|..#..|.#.#.|#...#",     // x
    ".....|.....|#...#|#...#|#...#|#...#|.####|....#|.###.", // y
    ".....|.....|#####|...#.|..#..|.#...|#####",     // z
    "...#.|..#..|..#..|.#...|..#..|..#..|...#.",     // {
    "..#..|..#..|..#..|..#..|..#..|..#..|..#..",     // |
    ".#...|..#..|..#..|...#.|..#..|..#..|.#...",     // }
    ".....|.....|.#...|#.#.#|...#.|.....|.....",     // ~
};
constexpr const char* kDegree = ".##..|#..#.|#..#.|.##..|.....|.....|.....";
constexpr const char* kMicro = ".....|.....|#...#|#...#|#...#|##..#|#.##.|#....|#....";

// Row bit masks (bit 4 = leftmost column) of a glyph string.
using Glyph = std::array<std::uint8_t, kGlyphHeight>;

Glyph parse(const char* art)
{
    Glyph rows{};
    int row = 0, column = 0;
    for (const char* p = art; *p && row < kGlyphHeight; ++p) {
        if (*p == '|') {
            ++row;
            column = 0;
            continue;
        }
        if (*p == '#' && column < kGlyphWidth)
            rows[std::size_t(row)] = std::uint8_t(rows[std::size_t(row)] | (1u << (kGlyphWidth - 1 - column)));
        ++column;
    }
    return rows;
}

struct Table {
    std::array<Glyph, 95> ascii{};
    Glyph degree{}, micro{};
    Table()
    {
        for (std::size_t i = 0; i < kAscii.size(); ++i)
            ascii[i] = parse(kAscii[i]);
        degree = parse(kDegree);
        micro = parse(kMicro);
    }
};

const Table& table()
{
    static const Table t;
    return t;
}

// The text split into lines of glyphs (UTF-8 ° and µ decoded, anything else outside
// printable ASCII shown as '?').
std::vector<std::vector<const Glyph*>> layout(std::string_view text)
{
    const Table& t = table();
    std::vector<std::vector<const Glyph*>> lines(1);
    for (std::size_t i = 0; i < text.size(); ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        if (c == '\n') {
            lines.emplace_back();
        } else if (c >= 32 && c <= 126) {
            lines.back().push_back(&t.ascii[c - 32]);
        } else if (c == 0xC2 && i + 1 < text.size() &&
                   (static_cast<unsigned char>(text[i + 1]) == 0xB0 ||
                    static_cast<unsigned char>(text[i + 1]) == 0xB5)) {
            lines.back().push_back(static_cast<unsigned char>(text[i + 1]) == 0xB0 ? &t.degree : &t.micro);
            ++i;
        } else if ((c & 0xC0) != 0x80) { // one '?' per unknown character, not per byte
            lines.back().push_back(&t.ascii['?' - 32]);
        }
    }
    return lines;
}

// Calls ink(column, row) for every inked font pixel of the text at scale 1.
template <typename Ink>
void forEachInked(std::string_view text, Ink&& ink)
{
    const auto lines = layout(text);
    for (std::size_t line = 0; line < lines.size(); ++line)
        for (std::size_t g = 0; g < lines[line].size(); ++g) {
            const Glyph& glyph = *lines[line][g];
            for (int row = 0; row < kGlyphHeight; ++row)
                for (int col = 0; col < kGlyphWidth; ++col)
                    if (glyph[std::size_t(row)] & (1u << (kGlyphWidth - 1 - col)))
                        ink(int(g) * kGlyphAdvance + col, int(line) * kLineAdvance + row);
        }
}

} // namespace

int textWidth(std::string_view text, int scale)
{
    std::size_t widest = 0;
    for (const auto& line : layout(text))
        widest = std::max(widest, line.size());
    return widest == 0 ? 0 : (int(widest) * kGlyphAdvance - 1) * scale;
}

int textHeight(std::string_view text, int scale)
{
    const auto lines = int(layout(text).size());
    return ((lines - 1) * kLineAdvance + kGlyphHeight) * scale;
}

std::string wrapText(std::string_view text, int maxWidth, int scale)
{
    std::string out, line;
    auto flush = [&] {
        out += (out.empty() ? "" : "\n") + line;
        line.clear();
    };
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t end = std::min(text.find_first_of(" \n", start), text.size());
        const std::string_view word = text.substr(start, end - start);
        const std::string joined = line.empty() ? std::string(word) : line + " " + std::string(word);
        if (!line.empty() && textWidth(joined, scale) > maxWidth)
            flush(), line = std::string(word);
        else
            line = joined;
        if (end < text.size() && text[end] == '\n')
            flush();
        start = end + 1;
    }
    flush();
    return out;
}

void drawText(image::Image8& im, int x, int y, std::string_view text, Rgb colour, int scale)
{
    scale = std::max(scale, 1);
    forEachInked(text, [&](int col, int row) {
        fillRect(im, x + col * scale, y + row * scale, scale, scale, colour);
    });
}

void drawTextUp(image::Image8& im, int x, int y, std::string_view text, Rgb colour, int scale)
{
    scale = std::max(scale, 1);
    const int width = textWidth(text, 1);
    // Font pixel (col, row) goes to (row, width - 1 - col) of the turned box.
    forEachInked(text, [&](int col, int row) {
        fillRect(im, x + row * scale, y + (width - 1 - col) * scale, scale, scale, colour);
    });
}

} // namespace camhead::pictures
