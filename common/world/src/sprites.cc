#include "sprites.h"

#include <array>
#include <map>
#include <string>

#include "lift/common/check.h"

namespace lift::world {
namespace {

uint32_t Rgb(int r, int g, int b) {
  return 0xFF000000u | (static_cast<uint32_t>(r) << 16) | (static_cast<uint32_t>(g) << 8) | static_cast<uint32_t>(b);
}

// Palette letters shared by all pixel art.
uint32_t PaletteColor(char c) {
  switch (c) {
    case '.': return 0;
    case 'W': return Rgb(238, 238, 235);                                           // white
    case 'w': return Rgb(196, 196, 190);                                           // wool shade
    case 'K': return Rgb(25, 22, 22);                                              // black
    case 'B': return Rgb(78, 52, 34);                                              // cow dark brown
    case 'F': return Rgb(196, 178, 158);                                           // pale face / horn / sheep legs
    case 'P': return Rgb(242, 150, 168);                                           // pig pink
    case 'p': return Rgb(196, 98, 118);                                            // dark pink
    case 'S': return Rgb(214, 182, 142);                                           // sheared sheep skin (tan)
    case 'R': return Rgb(215, 30, 30);                                             // red (comb, wattle)
    case 'E': return (static_cast<uint32_t>(kEmissiveAlpha) << 24) | 0x00FF2020u;  // glowing eye
    case 'Y': return Rgb(240, 196, 40);                                            // yellow (beak)
    case 'O': return Rgb(232, 140, 30);                                            // orange (legs)
    case 'G': return Rgb(92, 160, 72);                                             // zombie green
    case 'g': return Rgb(52, 104, 44);                                             // dark green
    case 'C': return Rgb(30, 150, 160);                                            // zombie shirt cyan
    case 'N': return Rgb(52, 56, 150);                                             // zombie pants navy
    case 'H': return Rgb(176, 112, 56);                                            // horse chestnut
    case 'h': return Rgb(60, 36, 18);                                              // horse mane
    case 'M': return Rgb(84, 72, 64);                                              // spider body
    case 'm': return Rgb(44, 38, 34);                                              // spider legs
    case 'L': return Rgb(200, 200, 205);                                           // light metal
    case 'l': return Rgb(130, 130, 138);                                           // mid metal
    case 'k': return Rgb(55, 55, 62);                                              // dark metal / empty bucket inside
    case 'U': return Rgb(50, 95, 230);                                             // water
    case 'D': return Rgb(60, 220, 215);                                            // diamond
    case 'd': return Rgb(190, 255, 250);                                           // diamond light
    case 'b': return Rgb(110, 74, 40);                                             // wood handle / bark
    case 'T': return Rgb(186, 150, 96);                                            // log rings
    case 'r': return Rgb(170, 40, 40);                                             // raw meat
    case 'q': return Rgb(232, 120, 120);                                           // raw meat light
    case 's': return Rgb(226, 176, 140);                                           // skin (hand)
    case 'n': return Rgb(140, 90, 50);                                             // leather
    case 'y': return Rgb(210, 180, 80);                                            // wheat
    case 'e': return Rgb(120, 160, 60);                                            // seeds / stem
    case 'u': return Rgb(134, 96, 67);                                             // dirt
    case 'a': return Rgb(219, 207, 163);                                           // sand
    case 'z': return Rgb(120, 110, 60);                                            // rotten flesh
    default: return Rgb(255, 0, 255);
  }
}

Sprite Make(const std::vector<std::string>& rows) {
  Sprite s;
  s.h = static_cast<int>(rows.size());
  s.w = static_cast<int>(rows[0].size());
  s.px.resize(static_cast<size_t>(s.w) * s.h);
  for (int y = 0; y < s.h; ++y) {
    LIFT_CHECK_MSG(static_cast<int>(rows[y].size()) == s.w, "ragged sprite row " << y << ": " << rows[y]);
    for (int x = 0; x < s.w; ++x) s.px[static_cast<size_t>(y) * s.w + x] = PaletteColor(rows[y][x]);
  }
  return s;
}

// Rotated 90 degrees clockwise (the top goes to the right): lying on its side.
Sprite Rotate(const Sprite& in) {
  Sprite s;
  s.w = in.h;
  s.h = in.w;
  s.px.resize(in.px.size());
  for (int y = 0; y < s.h; ++y) {
    for (int x = 0; x < s.w; ++x) {
      // out(x, y) = in(y, h-1-x)
      s.px[static_cast<size_t>(y) * s.w + x] = in.At(y, in.h - 1 - x);
    }
  }
  return s;
}

// 2x2 box filter of a 12x12 icon (transparent if most texels are).
Sprite Downsample(const Sprite& in) {
  Sprite s;
  s.w = in.w / 2;
  s.h = in.h / 2;
  s.px.assign(static_cast<size_t>(s.w) * s.h, 0);
  for (int y = 0; y < s.h; ++y) {
    for (int x = 0; x < s.w; ++x) {
      int r = 0, g = 0, b = 0, n = 0;
      for (int k = 0; k < 4; ++k) {
        const uint32_t p = in.At(2 * x + (k & 1), 2 * y + (k >> 1));
        if (p == 0) continue;
        r += (p >> 16) & 255;
        g += (p >> 8) & 255;
        b += p & 255;
        ++n;
      }
      if (n >= 2) s.px[static_cast<size_t>(y) * s.w + x] = Rgb(r / n, g / n, b / n);
    }
  }
  return s;
}

// The pixel art below is laid out one string per row, as it looks: not
// re-flowed by clang-format.
// clang-format off
// --- Entities (side views face right) ---------------------------------------

const std::vector<std::string> kCowSide = {
    "............F..F",
    "............BBBB",
    ".BBBBBBBBBBBBKBK",
    "BBWWWBBBBWWBBBBB",
    "BWWWWBBBBWWWBFFF",
    "BBWWBBBBBBWBBFKF",
    "BBBBBBBBBBBBBFFF",
    "BBBBBWWBBBBBB...",
    "BBBBWWWBBBBBB...",
    ".BB..BB..BB.BB..",
    ".BB..BB..BB.BB..",
    ".KK..KK..KK.KK..",
};
const std::vector<std::string> kCowFront = {
    "F........F",
    "FBBBBBBBBF",
    ".BKBBBBKB.",
    ".BBBBBBBB.",
    ".BFFFFFFB.",
    "BBFKFFKFBB",
    "WBFFFFFFBW",
    "WWBBBBBBWW",
    "BWWBBBBWWB",
    ".BB....BB.",
    ".BB....BB.",
    ".KK....KK.",
};
const std::vector<std::string> kSheepSide = {
    "................",
    "..wwwwwwwwww....",
    ".wWWWWWWWWWWwFF.",
    "wWWWWWWWWWWWWFKF",
    "wWWWWWWWWWWWWFFF",
    "wWWWWWWWWWWWWFF.",
    "wWWWWWWWWWWWWw..",
    ".wWWWWWWWWWWw...",
    "..wwwwwwwwww....",
    "..FF.FF..FF.FF..",
    "..FF.FF..FF.FF..",
    "..KK.KK..KK.KK..",
};
const std::vector<std::string> kSheepFront = {
    ".wwwwwwww.",
    "wWWWWWWWWw",
    "wWWFFFFWWw",
    "wWFKFFKFWw",
    "wWFFFFFFWw",
    "wWWFFFFWWw",
    "wWWWWWWWWw",
    "wWWWWWWWWw",
    ".wwwwwwww.",
    "..FF..FF..",
    "..FF..FF..",
    "..KK..KK..",
};
const std::vector<std::string> kShearedSide = {
    "................",
    "................",
    ".............FF.",
    "..SSSSSSSSSSSFKF",
    ".SSSSSSSSSSSSFFF",
    ".SSSSSSSSSSSSFF.",
    ".SSSSSSSSSSSS...",
    "..SSSSSSSSSS....",
    "..SSSSSSSSSS....",
    "..FF.FF..FF.FF..",
    "..FF.FF..FF.FF..",
    "..KK.KK..KK.KK..",
};
const std::vector<std::string> kShearedFront = {
    "..........",
    "..........",
    "...FFFF...",
    "..FKFFKF..",
    "..FFFFFF..",
    ".SSFFFFSS.",
    ".SSSSSSSS.",
    ".SSSSSSSS.",
    "..SSSSSS..",
    "..FF..FF..",
    "..FF..FF..",
    "..KK..KK..",
};
const std::vector<std::string> kPigSide = {
    "................",
    "...........PPPP.",
    ".PPPPPPPPPPPPKPP",
    "PPPPPPPPPPPPPPpp",
    "PPPPPPPPPPPPPPpK",
    "PPPPPPPPPPPPPPpp",
    "PPPPPPPPPPPPPP..",
    ".PPPPPPPPPPPP...",
    ".PP..PP..PP.PP..",
    ".pp..pp..pp.pp..",
};
const std::vector<std::string> kPigFront = {
    "PPPPPPPPPP",
    "PKPPPPPPKP",
    "PPPppppPPP",
    "PPPpKKpPPP",
    "PPPppppPPP",
    "PPPPPPPPPP",
    ".pp....pp.",
    ".pp....pp.",
};
const std::vector<std::string> kChickenSide = {
    "....RR..",
    "....WWW.",
    "....WKWY",
    "....WWWY",
    "W..WWWR.",
    "WWWWWWW.",
    "WWWWWWW.",
    ".WWWWW..",
    "..O.O...",
    "..O.O...",
};
const std::vector<std::string> kChickenFront = {
    "..RR..",
    ".WWWW.",
    ".KWWK.",
    ".WYYW.",
    "WWRRWW",
    "WWWWWW",
    "WWWWWW",
    ".WWWW.",
    ".O..O.",
    ".O..O.",
};
const std::vector<std::string> kHorseSide = {
    "............hH..",
    "...........hHHH.",
    "...........hHKHH",
    "..........hHHHHH",
    "..........hHH.KK",
    ".........hHHH...",
    ".HHHHHHHHHHHH...",
    "hHHHHHHHHHHHH...",
    "hHHHHHHHHHHHH...",
    "h.HHHHHHHHHHH...",
    "..HHHHHHHHHH....",
    "..HH.HH..HH.HH..",
    "..HH.HH..HH.HH..",
    "..HH.HH..HH.HH..",
    "..HH.HH..HH.HH..",
    "..KK.KK..KK.KK..",
};
const std::vector<std::string> kHorseFront = {
    "...h..h...",
    "...hHHh...",
    "...HhhH...",
    "...KHHK...",
    "...HHHH...",
    "...HHHH...",
    "...KHHK...",
    "..HHHHHH..",
    ".HHHHHHHH.",
    ".HHHHHHHH.",
    ".HHHHHHHH.",
    "..HH..HH..",
    "..HH..HH..",
    "..HH..HH..",
    "..HH..HH..",
    "..KK..KK..",
};
const std::vector<std::string> kSpiderSide = {
    "..m..m...m..m...",
    ".m.mm.m.m.mm.m..",
    "m.MMMMMMMMMMMM..",
    ".MMMMMMMMMMMMMEM",
    "MMMMMMMMMMMMMMMM",
    ".MMMMMMMMMMMMMEM",
    "m.MMMMMMMMMMMM..",
    "m.m.m.m..m.m.m.m",
};
const std::vector<std::string> kSpiderFront = {
    "mm............mm",
    "..mm..MMMM..mm..",
    "....mMMMMMMm....",
    "mm.MMEMMMMEMM.mm",
    "..mMMMEMMEMMMm..",
    "mmMMMMMMMMMMMMmm",
    "...mMMMMMMMMm...",
    "mm..m......m..mm",
};
const std::vector<std::string> kZombieSide = {
    "..GGGG....",
    "..GGGKG...",
    "..GGGGG...",
    "..gGGG....",
    "..CCCCCCCC",
    "..CCCGGGGG",
    "..CCCC....",
    "..CCCC....",
    "..CCCC....",
    "..CCCC....",
    "..NNNN....",
    "..NNNN....",
    "..NNNN....",
    "..NNNN....",
    "..NNNN....",
    "..KKKK....",
};
const std::vector<std::string> kZombieFront = {
    "..gGGg..",
    "..GGGG..",
    "..KGGK..",
    "..GggG..",
    "CCCCCCCC",
    "GCCCCCCG",
    "GCCCCCCG",
    "GCCCCCCG",
    "G.CCCC.G",
    "..CCCC..",
    "..NNNN..",
    "..NNNN..",
    "..NNNN..",
    "..N..N..",
    "..N..N..",
    "..K..K..",
};

struct LookStore {
  std::array<Sprite, 4 * (kNumSpecies + 1)> sprites;
  std::array<EntityLook, kNumSpecies + 1> looks;  // last: sheared sheep
  LookStore() {
    struct Def {
      const std::vector<std::string>* side;
      const std::vector<std::string>* front;
      float side_w, front_w, h;
    };
    const Def defs[kNumSpecies + 1] = {
        {&kCowSide, &kCowFront, 1.5f, 0.95f, 1.4f},
        {&kSheepSide, &kSheepFront, 1.35f, 0.95f, 1.3f},
        {&kChickenSide, &kChickenFront, 0.6f, 0.45f, 0.8f},
        {&kPigSide, &kPigFront, 1.25f, 0.9f, 0.9f},
        {&kHorseSide, &kHorseFront, 1.8f, 1.0f, 1.8f},
        {&kSpiderSide, &kSpiderFront, 1.6f, 1.5f, 0.9f},
        {&kZombieSide, &kZombieFront, 0.75f, 0.75f, 1.95f},
        {&kShearedSide, &kShearedFront, 1.35f, 0.95f, 1.3f},
    };
    for (int i = 0; i <= kNumSpecies; ++i) {
      sprites[4 * i] = Make(*defs[i].side);
      sprites[4 * i + 1] = Make(*defs[i].front);
      sprites[4 * i + 2] = Rotate(sprites[4 * i]);
      sprites[4 * i + 3] = Rotate(sprites[4 * i + 1]);
      looks[i] = EntityLook{&sprites[4 * i],     &sprites[4 * i + 1], &sprites[4 * i + 2],
                            &sprites[4 * i + 3], defs[i].side_w,      defs[i].front_w,
                            defs[i].h};
    }
  }
};

// --- Items (12x12) ------------------------------------------------------------

std::vector<std::string> Bucket(char fill) {
  std::string f(8, fill);
  return {
      "............",
      "............",
      ".LLLLLLLLLL.",
      ".L" + f + "L.",
      ".LL" + f.substr(0, 6) + "LL.",
      "..LLLLLLLL..",
      "..LlLLLLlL..",
      "..LLLLLLLL..",
      "...LlLLlL...",
      "...LLLLLL...",
      "....llll....",
      "............",
  };
}

std::vector<std::string> Cube(char light, char main, char dark) {
  std::string l(1, light), m(1, main), d(1, dark);
  auto rep = [](const std::string& s, int n) {
    std::string o;
    for (int i = 0; i < n; ++i) o += s;
    return o;
  };
  return {
      "............",
      "....." + rep(l, 2) + ".....",
      "..." + rep(l, 6) + "...",
      "." + rep(l, 10) + ".",
      "." + rep(m, 5) + rep(d, 5) + ".",
      "." + rep(m, 5) + rep(d, 5) + ".",
      "." + rep(m, 5) + rep(d, 5) + ".",
      "." + rep(m, 5) + rep(d, 5) + ".",
      "." + rep(m, 5) + rep(d, 5) + ".",
      "..." + rep(m, 3) + rep(d, 3) + "...",
      "....." + m + d + ".....",
      "............",
  };
}

std::vector<std::string> Meat(char light, char main, char bone) {
  std::vector<std::string> rows = {
      "............",
      "......mmmm..",
      ".....mmllmm.",
      "....mmllllm.",
      "....mmmllmm.",
      "....mmmmmm..",
      "...bmmmmm...",
      "..bb.mm.....",
      ".bb.........",
      "bb..........",
      "b...........",
      "............",
  };
  for (auto& r : rows) {
    for (char& c : r) {
      if (c == 'm') c = main;
      else if (c == 'l') c = light;
      else if (c == 'b') c = bone;
    }
  }
  return rows;
}

const std::vector<std::string> kSword = {
    "..........dd",
    ".........dDd",
    "........dDd.",
    ".......dDd..",
    "......dDd...",
    ".....dDd....",
    "..b.dDd.....",
    "...bDd......",
    "...bb.......",
    "..bb.b......",
    ".bb.........",
    "bb..........",
};
const std::vector<std::string> kShears = {
    "............",
    ".........LL.",
    "........LLl.",
    ".......LLl..",
    ".....LLLl...",
    "....lLLL....",
    "...LLlLL....",
    "..kk..lL....",
    ".k..k..LL...",
    ".k..k...L...",
    "..kk........",
    "............",
};
const std::vector<std::string> kLogIcon = {
    "............",
    "..TTTTTTTT..",
    ".TTbbbbbbTT.",
    ".TbTTTTTTbT.",
    ".TbTbbbbTbT.",
    ".TTTTTTTTTT.",
    ".bbBbbbBbbb.",
    ".bBbbBbbbBb.",
    ".bbbBbbBbbb.",
    ".bBbbbBbbBb.",
    ".bbbBbbbBbb.",
    "............",
};
const std::vector<std::string> kFeather = {
    "............",
    ".........WW.",
    "........WWW.",
    ".......WWWW.",
    "......WWWW..",
    ".....WWWW...",
    "....WWWW....",
    "...WWWW.....",
    "...ww.......",
    "..w.........",
    ".w..........",
    "............",
};
const std::vector<std::string> kString = {
    "............",
    "..WW........",
    ".W..W.......",
    ".W...W......",
    "..W...W.....",
    "......W.....",
    ".......W....",
    ".......W..W.",
    "........W.W.",
    ".........W..",
    "............",
    "............",
};
const std::vector<std::string> kEye = {
    "............",
    "............",
    "....rrrr....",
    "...rqqqqr...",
    "..rqqKKqqr..",
    "..rqKKKKqr..",
    "..rqKKKKqr..",
    "..rqqKKqqr..",
    "...rqqqqr...",
    "....rrrr....",
    "............",
    "............",
};
const std::vector<std::string> kWheatIcon = {
    "............",
    "...y..y..y..",
    "..yy.yy.yy..",
    "...yy.yy.y..",
    "..yy.yy.yy..",
    "...yyyyyy...",
    "....yyyy....",
    ".....ee.....",
    ".....ee.....",
    "....e..e....",
    "...e....e...",
    "............",
};
const std::vector<std::string> kFlowerIcon = {
    "............",
    "....RR......",
    "...RYYR.....",
    "...RYYR.....",
    "....RR......",
    ".....e......",
    ".....e..e...",
    ".....eee....",
    ".....e......",
    ".....e......",
    ".....e......",
    "............",
};
const std::vector<std::string> kSeeds = {
    "............",
    "............",
    "....e...e...",
    "..e...e.....",
    "......e..e..",
    "...e.e......",
    ".e.....e.e..",
    "....e.......",
    "..e...e..e..",
    "......e.....",
    "............",
    "............",
};
const std::vector<std::string> kLeather = {
    "............",
    "..nnn..nnn..",
    ".nnnnnnnnnn.",
    ".nnnbnnnnnn.",
    "..nnnnnnbn..",
    "..nnnnnnnn..",
    "..nnbnnnnn..",
    "..nnnnnnnn..",
    ".nnnnnnbnnn.",
    ".nnnnnnnnnn.",
    "..nnn..nnn..",
    "............",
};
const std::vector<std::string> kHand = {
    "............",
    "............",
    "............",
    ".......ssss.",
    "......sssss.",
    ".....ssssss.",
    "....ssssss..",
    "...ssssss...",
    "...sssss....",
    "..sssss.....",
    "..ssss......",
    ".ssss.......",
};

struct IconStore {
  std::array<Sprite, kNumItems> big;
  std::array<Sprite, kNumItems> small;
  Sprite hand;
  IconStore() {
    auto set = [&](Item i, const std::vector<std::string>& rows) {
      big[static_cast<int>(i)] = Make(rows);
    };
    set(Item::kNone, std::vector<std::string>(12, std::string(12, '.')));
    set(Item::kBucket, Bucket('k'));
    set(Item::kMilkBucket, Bucket('W'));
    set(Item::kWaterBucket, Bucket('U'));
    set(Item::kShears, kShears);
    set(Item::kDiamondSword, kSword);
    set(Item::kWool, Cube('W', 'W', 'w'));
    set(Item::kRawChicken, Meat('q', 'P', 'W'));
    set(Item::kFeather, kFeather);
    set(Item::kBeef, Meat('q', 'r', 'W'));
    set(Item::kLeather, kLeather);
    set(Item::kMutton, Meat('P', 'r', 'W'));
    set(Item::kPorkchop, Meat('P', 'q', 'P'));
    set(Item::kLog, kLogIcon);
    set(Item::kString, kString);
    set(Item::kSpiderEye, kEye);
    set(Item::kRottenFlesh, Meat('e', 'z', 'z'));
    set(Item::kDirt, Cube('e', 'u', 'b'));
    set(Item::kSand, Cube('a', 'a', 'y'));
    set(Item::kWheat, kWheatIcon);
    set(Item::kFlower, kFlowerIcon);
    set(Item::kWheatSeeds, kSeeds);
    for (int i = 0; i < kNumItems; ++i) small[i] = Downsample(big[i]);
    hand = Make(kHand);
  }
};

const std::vector<std::string> kTallGrass = {
    "........",
    "..e...e.",
    "..g.e.e.",
    ".eg.g.e.",
    ".g.eg.ge",
    "eg.g.ge.",
    ".geggge.",
    "gggggggg",
};
const std::vector<std::string> kFlowerPlant = {
    "..RR....",
    ".RYYR...",
    ".RYYR.Y.",
    "..RR.YYY",
    "...e..Y.",
    "...e.e..",
    "..eeee..",
    "...ee...",
};
const std::vector<std::string> kWheatPlant = {
    "y.y.yy.y",
    "yyy.yyyy",
    "y.yyy.yy",
    ".y.y.y.y",
    "yy.y.yy.",
    ".y.yy.y.",
    "ey.y.ye.",
    "e.ee.ee.",
};
const std::vector<std::string> kSunflowerPlant = {
    "..YYYY..",
    ".YYYYYY.",
    "YYbbbbYY",
    "YYbbbbYY",
    "YYbbbbYY",
    ".YYYYYY.",
    "..YYYY..",
    "...ee...",
    "...e....",
    "..ee.ee.",
    ".eeee...",
    "...e....",
    "...ee...",
    ".eee.ee.",
    "...ee...",
    "...e....",
};

struct PlantStore {
  Sprite grass = Make(kTallGrass);
  Sprite flower = Make(kFlowerPlant);
  Sprite wheat = Make(kWheatPlant);
  Sprite sunflower = Make(kSunflowerPlant);
  std::array<Sprite, 5> cracks;
  PlantStore() {
    const std::vector<std::string> c4 = {
        "K..K...K",
        ".K.K..K.",
        "..KK.K..",
        "KK.KKKKK",
        "..KK.K..",
        ".K..K.K.",
        "K..K...K",
        "..K....K",
    };
    // Stage k keeps the crack texels whose hash < k/4.
    for (int stage = 0; stage <= 4; ++stage) {
      Sprite s = Make(c4);
      for (size_t i = 0; i < s.px.size(); ++i) {
        const uint32_t h = (static_cast<uint32_t>(i) * 2654435761u) >> 28;  // 0..15
        if (s.px[i] != 0 && static_cast<int>(h) >= stage * 4) s.px[i] = 0;
      }
      cracks[stage] = s;
    }
  }
};

// clang-format on

const LookStore& Looks() {
  static const LookStore store;
  return store;
}
const IconStore& Icons() {
  static const IconStore store;
  return store;
}
const PlantStore& Plants() {
  static const PlantStore store;
  return store;
}

}  // namespace

const EntityLook& LookOf(Species species, bool sheared) {
  if (species == Species::kSheep && sheared) return Looks().looks[kNumSpecies];
  return Looks().looks[static_cast<int>(species)];
}

const Sprite& ItemIcon(Item item) { return Icons().big[static_cast<int>(item)]; }
const Sprite& ItemIconSmall(Item item) { return Icons().small[static_cast<int>(item)]; }
const Sprite& HandSprite() { return Icons().hand; }

const Sprite& PlantSprite(Block block) {
  switch (block) {
    case Block::kFlower: return Plants().flower;
    case Block::kWheat: return Plants().wheat;
    case Block::kSunflower: return Plants().sunflower;
    default: return Plants().grass;
  }
}

const Sprite& PuffSprite() {
  static const Sprite* puff = new Sprite(Make({".WW.", "WWWW", "WWWW", ".WW."}));
  return *puff;
}

const Sprite& CrackSprite(int stage) {
  if (stage < 0) stage = 0;
  if (stage > 4) stage = 4;
  return Plants().cracks[stage];
}

}  // namespace lift::world
