#include "fungraph/query/task_lexicon.h"

#include <set>
#include <sstream>

namespace fungraph::query::lexicon {
namespace {

using A = Affordance;

std::vector<AffordanceWeight> W(std::initializer_list<std::pair<A, double>> list) {
  std::vector<AffordanceWeight> out;
  for (const auto& [a, w] : list) out.push_back({a, w});
  return out;
}

}  // namespace

const std::vector<Concept>& Concepts() {
  using K = ConceptKind;
  // Object classes follow ARKitScenes (cabinet, refrigerator, stove, ...) plus the open-vocabulary
  // names FunGraph's labeller produces (dresser, nightstand, radiator, light switch, ...).
  static const std::vector<Concept> kConcepts = {
      // Storage furniture: ARKitScenes calls all of it "cabinet".
      {"cabinet",
       K::kObject,
       {"cabinet", "cupboard", "sideboard", "credenza", "tv stand", "tv cabinet", "kitchen cabinet",
        "storage unit", "locker", "vanity", "chest"},
       {}},
      {"dresser",
       K::kObject,
       {"dresser", "chest of drawers", "drawer chest", "commode", "bureau", "drawer unit",
        "drawer cabinet"},
       {"cabinet"}},
      {"nightstand",
       K::kObject,
       {"nightstand", "night stand", "bedside table", "bedside cabinet", "night table",
        "bedside drawer"},
       {"cabinet", "table"}},
      {"wardrobe", K::kObject, {"wardrobe", "closet", "armoire", "clothes cabinet"}, {"cabinet"}},
      {"shelf", K::kObject, {"shelf", "bookshelf", "bookcase", "shelving"}, {"cabinet"}},
      {"refrigerator", K::kObject, {"refrigerator", "fridge", "fridge freezer"}, {}},
      {"freezer", K::kObject, {"freezer", "freezer compartment"}, {"refrigerator"}},
      {"stove",
       K::kObject,
       {"stove", "stovetop", "stove top", "cooktop", "hob", "range", "cooker"},
       {}},
      {"oven", K::kObject, {"oven"}, {"stove"}},
      {"microwave", K::kObject, {"microwave", "microwave oven"}, {}},
      {"dishwasher", K::kObject, {"dishwasher"}, {}},
      {"washer", K::kObject, {"washing machine", "washer", "laundry machine", "dryer"}, {}},
      {"kettle", K::kObject, {"kettle", "coffee machine", "coffee maker", "toaster"}, {}},
      {"sink", K::kObject, {"sink", "basin", "washbasin", "wash basin"}, {}},
      {"faucet", K::kObject, {"faucet", "tap", "mixer tap", "water tap"}, {}},
      {"toilet", K::kObject, {"toilet", "toilet bowl", "wc", "lavatory"}, {}},
      {"bin",
       K::kObject,
       {"bin", "trash can", "trash bin", "garbage can", "garbage bin", "waste bin", "wastebasket",
        "dustbin", "rubbish bin", "trashcan", "pedal bin"},
       {}},
      {"shower", K::kObject, {"shower"}, {}},
      {"bathtub", K::kObject, {"bathtub", "bath tub", "tub", "bath"}, {}},
      {"light",
       K::kObject,
       {"light", "ceiling light", "lights", "light fixture", "chandelier", "spotlight"},
       {}},
      {"lamp",
       K::kObject,
       {"lamp", "table lamp", "floor lamp", "desk lamp", "bedside lamp"},
       {"light"}},
      {"radiator", K::kObject, {"radiator", "heater", "heating", "radiator heater"}, {}},
      {"tv", K::kObject, {"tv", "television", "tv monitor", "monitor", "screen", "display"}, {}},
      {"remote", K::kObject, {"remote control", "remote", "controller"}, {}},
      {"keyboard", K::kObject, {"keyboard"}, {}},
      {"computer", K::kObject, {"computer", "laptop", "pc"}, {}},
      {"fan", K::kObject, {"fan", "ceiling fan", "ventilator", "air conditioner"}, {}},
      {"window", K::kObject, {"window", "window door", "balcony door", "skylight"}, {}},
      {"table",
       K::kObject,
       {"table", "coffee table", "center table", "centre table", "dining table", "side table",
        "counter", "countertop", "worktop"},
       {}},
      {"desk", K::kObject, {"desk", "work desk", "writing desk"}, {"table"}},
      {"bed", K::kObject, {"bed"}, {}},
      {"sofa", K::kObject, {"sofa", "couch", "armchair"}, {}},
      {"chair", K::kObject, {"chair", "stool"}, {}},
      {"curtain", K::kObject, {"curtain", "blind", "drape"}, {}},
      {"stroller", K::kObject, {"stroller", "toy stroller", "pram", "buggy"}, {}},
      {"mirror", K::kObject, {"mirror"}, {}},
      {"vase", K::kObject, {"vase", "flower vase", "flowers", "plant"}, {}},
      {"picture", K::kObject, {"picture", "painting", "photo", "frame", "poster"}, {}},
      {"wall", K::kObject, {"wall"}, {}},
      {"fireplace", K::kObject, {"fireplace"}, {}},
      {"doorbell", K::kObject, {"doorbell", "intercom", "bell"}, {}},
      {"phone", K::kObject, {"phone", "telephone"}, {}},
      // Parts: the piece that moves, carrying the functional element.
      {"drawer", K::kPart, {"drawer"}, {}},
      {"door", K::kPart, {"door", "cabinet door", "room door", "front door", "entrance door"}, {}},
      {"lid", K::kPart, {"lid", "cover", "flap"}, {}},
      {"part", K::kPart, {"part", "side", "section", "compartment", "panel", "wing"}, {}},
      // Functional elements.
      {"handle", K::kElement, {"handle", "pull", "grip", "door handle", "drawer handle"}, {}},
      {"knob", K::kElement, {"knob", "control knob", "burner", "hotplate", "hot plate"}, {}},
      {"dial",
       K::kElement,
       {"dial", "thermostat", "thermostat dial", "valve", "radiator valve", "thermostatic valve"},
       {"knob"}},
      {"button", K::kElement, {"button", "push button", "power button", "flush button"}, {}},
      {"switch", K::kElement, {"switch", "light switch", "wall switch", "power switch"}, {}},
      {"pedal", K::kElement, {"pedal", "foot pedal"}, {}},
      {"socket",
       K::kElement,
       {"socket", "outlet", "power outlet", "power socket", "wall socket", "electrical outlet",
        "power strip", "power supply", "extension cord"},
       {}},
      {"plug", K::kElement, {"plug", "power plug", "cable", "charger", "power cord"}, {}},
      {"lever", K::kElement, {"lever", "flush lever"}, {}},
      {"key", K::kElement, {"key", "number pad", "numpad", "keypad", "numeric keypad"}, {}},
      // Rooms and fillers carry no grounding information.
      {"room",
       K::kRoom,
       {"room", "kitchen", "bathroom", "bedroom", "living room", "hallway", "corridor", "office",
        "apartment", "house", "toilet room"},
       {}},
      {"filler",
       K::kFiller,
       {"device", "appliance", "temperature", "heat",    "water",   "power", "it",     "them",
        "one",    "way",       "music",       "volume",  "channel", "air",   "flow",   "intensity",
        "level",  "mode",      "something",   "clothes", "dishes",  "food",  "things", "item"},
       {}},
  };
  return kConcepts;
}

const std::vector<Verb>& Verbs() {
  // Weights: 1 = the usual affordance of the action, lower = plausible alternatives. "open"
  // covers handles (hook_pull), knobs (pinch_pull), door and window handles (hook_turn), and,
  // less often, pedals and push-to-open buttons.
  static const std::vector<Verb> kVerbs = {
      {"turn on",
       {"turn", "switch", "power"},
       "on",
       W({{A::kTipPush, 1}, {A::kKeyPress, 1}, {A::kRotate, 0.4}, {A::kHookTurn, 0.2}})},
      {"turn off",
       {"turn", "switch", "power"},
       "off",
       W({{A::kTipPush, 1}, {A::kKeyPress, 1}, {A::kRotate, 0.4}, {A::kHookTurn, 0.2}})},
      {"plug in", {"plug"}, "in", W({{A::kPlugIn, 1}, {A::kUnplug, 0.3}})},
      {"step on", {"step", "stomp", "tread"}, "", W({{A::kFootPush, 1}, {A::kTipPush, 0.3}})},
      {"open",
       {"open", "close", "shut", "reopen"},
       "",
       W({{A::kHookPull, 1},
          {A::kPinchPull, 1},
          {A::kHookTurn, 0.8},
          {A::kFootPush, 0.5},
          {A::kTipPush, 0.4},
          {A::kKeyPress, 0.3},
          {A::kRotate, 0.2}})},
      {"pull",
       {"pull", "slide", "lift", "raise"},
       "",
       W({{A::kHookPull, 1}, {A::kPinchPull, 1}, {A::kHookTurn, 0.5}})},
      {"press",
       {"press", "push", "hit", "tap", "click", "ring", "buzz", "call"},
       "",
       W({{A::kTipPush, 1}, {A::kKeyPress, 1}, {A::kFootPush, 0.5}})},
      {"switch",
       {"switch", "toggle", "activate", "deactivate", "start", "stop", "light", "dim", "brighten",
        "illuminate", "power"},
       "",
       W({{A::kTipPush, 1}, {A::kKeyPress, 1}, {A::kRotate, 0.4}})},
      {"adjust",
       {"adjust", "set", "regulate", "change", "control", "increase", "decrease", "lower", "reduce",
        "tune", "modify", "dial", "heat", "cool", "warm", "select", "choose"},
       "",
       W({{A::kRotate, 1}, {A::kKeyPress, 0.4}, {A::kTipPush, 0.3}, {A::kHookTurn, 0.3}})},
      {"turn", {"turn", "rotate", "twist", "spin"}, "", W({{A::kRotate, 1}, {A::kHookTurn, 0.8}})},
      {"flush",
       {"flush"},
       "",
       W({{A::kTipPush, 1}, {A::kKeyPress, 0.8}, {A::kHookTurn, 0.6}, {A::kHookPull, 0.4}})},
      {"plug in",
       {"plug", "insert", "connect", "charge", "attach"},
       "",
       W({{A::kPlugIn, 1}, {A::kUnplug, 0.3}})},
      {"unplug",
       {"unplug", "disconnect", "detach", "remove"},
       "",
       W({{A::kUnplug, 1}, {A::kPlugIn, 0.3}})},
      {"type", {"type", "write", "enter", "input"}, "", W({{A::kKeyPress, 1}})},
      {"lock", {"lock", "unlock", "bolt"}, "", W({{A::kHookTurn, 1}, {A::kRotate, 0.8}})},
      {"fill",
       {"fill", "wash", "rinse", "drain", "run", "pour"},
       "",
       W({{A::kRotate, 1}, {A::kHookTurn, 1}, {A::kTipPush, 0.4}})},
      {"use", {"use", "operate", "work"}, "", {}},
  };
  return kVerbs;
}

const std::vector<ObjectPrior>& ObjectPriors() {
  static const std::vector<ObjectPrior> kPriors = {
      // Bins open with a foot pedal.
      {{"open"}, {"bin"}, W({{A::kFootPush, 1}})},
      // Microwaves open with a button as often as with a handle.
      {{"open"}, {"microwave"}, W({{A::kKeyPress, 0.9}, {A::kTipPush, 0.9}})},
      // Windows open with a turning handle.
      {{"open"}, {"window"}, W({{A::kHookTurn, 1}})},
      {{"open"}, {"door"}, W({{A::kHookTurn, 1}})},
      // Heat and temperature are set with knobs and dials.
      {{"adjust", "turn on", "turn off", "switch", "turn"},
       {"stove", "radiator", "faucet", "washer", "dial", "knob"},
       W({{A::kRotate, 1}})},
      {{"turn on", "turn off", "fill", "open"},
       {"faucet"},
       W({{A::kRotate, 1}, {A::kHookTurn, 1}})},
      {{"turn on", "turn off", "switch"},
       {"light", "tv", "fan", "computer", "switch", "button"},
       W({{A::kTipPush, 1}, {A::kKeyPress, 1}})},
      {{"type", "press", "use", "turn on", "turn off", "switch"},
       {"keyboard", "remote", "phone", "key"},
       W({{A::kKeyPress, 1}})},
      {{}, {"pedal"}, W({{A::kFootPush, 1}})},
      {{}, {"socket"}, W({{A::kPlugIn, 1}})},
      {{"unplug"}, {"socket", "plug"}, W({{A::kUnplug, 1}})},
  };
  return kPriors;
}

const Concept* FindConcept(const std::string& name) {
  for (const auto& c : Concepts())
    if (c.name == name) return &c;
  return nullptr;
}

bool IsA(const std::string& name, const std::string& ancestor) {
  if (name == ancestor) return true;
  const Concept* c = FindConcept(name);
  if (!c) return false;
  for (const auto& b : c->broader)
    if (IsA(b, ancestor)) return true;
  return false;
}

bool IsStopWord(const std::string& word) {
  static const std::set<std::string> kStop = {
      "the",    "a",       "an",     "of",       "to",         "and",     "or",       "please",
      "that",   "which",   "is",     "are",      "it",         "its",     "this",     "these",
      "those",  "located", "placed", "situated", "positioned", "mounted", "standing", "hanging",
      "there",  "in",      "inside", "into",     "for",        "up",      "down",     "out",
      "then",   "so",      "you",    "can",      "be",         "as",      "at",       "using",
      "with",   "from",    "on",     "off",      "one",        "make",    "sure",     "my",
      "your",   "their",   "his",    "her",      "get",        "go",      "some",     "any",
      "room's", "rooms",   "by",     "hand",     "foot"};
  return kStop.count(word) > 0;
}

bool IsAttribute(const std::string& word) {
  static const std::set<std::string> kAttributes = {
      "white",    "black",  "red",           "blue",          "green",   "brown",  "grey",
      "gray",     "yellow", "orange",        "pink",          "purple",  "silver", "golden",
      "gold",     "beige",  "dark",          "light-colored", "wooden",  "wood",   "metal",
      "metallic", "glass",  "plastic",       "small",         "big",     "large",  "tall",
      "short",    "long",   "little",        "tiny",          "huge",    "round",  "square",
      "old",      "new",    "white-colored", "single",        "double",  "main",   "kitchen's",
      "sliding",  "base",   "corner",        "built-in",      "mirrored"};
  return kAttributes.count(word) > 0;
}

std::vector<std::string> SplitWords(const std::string& phrase) {
  std::vector<std::string> words;
  std::istringstream in(phrase);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

const std::vector<Phrase>& Phrases() {
  static const std::vector<Phrase> kPhrases = [] {
    std::vector<Phrase> p;
    auto add = [&](PhraseKind k, std::initializer_list<const char*> list, int value) {
      for (const char* s : list) p.push_back({k, SplitWords(s), value});
    };
    using R = Relation;
    add(PhraseKind::kRelation,
        {"next to",     "beside",     "besides",     "by",          "near",        "nearby",
         "close to",    "closest to", "nearest to",  "nearest",     "adjacent to", "behind",
         "in front of", "opposite",   "opposite to", "across from", "from",        "at",
         "facing",      "alongside",  "along",       "against"},
        static_cast<int>(R::kNear));
    add(PhraseKind::kRelation, {"above", "over"}, static_cast<int>(R::kAbove));
    add(PhraseKind::kRelation, {"below", "under", "beneath", "underneath"},
        static_cast<int>(R::kBelow));
    add(PhraseKind::kRelation, {"on", "on top of", "atop", "onto", "upon"},
        static_cast<int>(R::kOn));
    add(PhraseKind::kRelation, {"with", "that has", "which has", "having"},
        static_cast<int>(R::kNear));  // becomes kSupports when "on top" follows
    add(PhraseKind::kRelation, {"between", "in between"}, static_cast<int>(R::kBetween));
    add(PhraseKind::kRelation,
        {"to the left of", "left of", "on the left side of", "on the left of", "at the left of",
         "to the left side of", "left side of", "on the left hand side of", "left from"},
        static_cast<int>(R::kLeftOf));
    add(PhraseKind::kRelation,
        {"to the right of", "right of", "on the right side of", "on the right of",
         "at the right of", "to the right side of", "right side of", "on the right hand side of",
         "right from"},
        static_cast<int>(R::kRightOf));
    add(PhraseKind::kInstrument, {"using", "with the help of", "via", "by using", "by means of"},
        0);
    add(PhraseKind::kVertical,
        {"top", "upper", "uppermost", "topmost", "highest", "upmost", "higher", "top most",
         "at the top", "on the top"},
        static_cast<int>(Vertical::kTop));
    add(PhraseKind::kVertical,
        {"bottom", "lower", "lowest", "bottommost", "at the bottom", "on the bottom"},
        static_cast<int>(Vertical::kBottom));
    add(PhraseKind::kVertical, {"middle", "center", "centre", "central", "in the middle"},
        static_cast<int>(Vertical::kMiddle));
    add(PhraseKind::kHorizontal,
        {"left", "leftmost", "left hand", "left-hand", "on the left", "to the left", "far left"},
        static_cast<int>(Horizontal::kLeft));
    add(PhraseKind::kHorizontal,
        {"right", "rightmost", "right hand", "right-hand", "on the right", "to the right",
         "far right"},
        static_cast<int>(Horizontal::kRight));
    const char* ordinals[][2] = {{"first", "1st"},  {"second", "2nd"}, {"third", "3rd"},
                                 {"fourth", "4th"}, {"fifth", "5th"},  {"sixth", "6th"}};
    for (int k = 0; k < 6; ++k) add(PhraseKind::kOrdinal, {ordinals[k][0], ordinals[k][1]}, k + 1);
    add(PhraseKind::kOrdinal, {"last", "final"}, -1);
    add(PhraseKind::kOrdinalFrom, {"from the top", "from top", "from above"},
        static_cast<int>(OrdinalFrom::kTop));
    add(PhraseKind::kOrdinalFrom, {"from the bottom", "from bottom", "from below"},
        static_cast<int>(OrdinalFrom::kBottom));
    add(PhraseKind::kOrdinalFrom, {"from the left", "from left"},
        static_cast<int>(OrdinalFrom::kLeft));
    add(PhraseKind::kOrdinalFrom, {"from the right", "from right"},
        static_cast<int>(OrdinalFrom::kRight));
    add(PhraseKind::kAll, {"both", "all", "every", "each", "all of the", "both of the"}, 0);
    add(PhraseKind::kOneOf, {"one of", "any of", "either", "one of the", "a single"}, 0);
    add(PhraseKind::kOnTop, {"on top", "on it", "on its top", "on top of it"}, 0);
    return p;
  }();
  return kPhrases;
}

std::vector<AffordanceWeight> PartAffordances(const std::string& part) {
  using A = Affordance;
  if (part == "drawer") return {{A::kHookPull, 1}, {A::kPinchPull, 1}, {A::kHookTurn, 0.2}};
  if (part == "door")
    return {{A::kHookPull, 1},
            {A::kPinchPull, 1},
            {A::kHookTurn, 1},
            {A::kTipPush, 0.5},
            {A::kKeyPress, 0.3}};
  if (part == "lid") return {{A::kHookPull, 1}, {A::kPinchPull, 1}, {A::kFootPush, 0.6}};
  return {};
}

bool IsInstrument(const std::string& concept_name) {
  return concept_name == "remote" || concept_name == "keyboard" || concept_name == "phone";
}

}  // namespace fungraph::query::lexicon
