#pragma once
// Offline parsing of SceneFun3D-style task descriptions ("Open the top drawer of the dresser",
// "Turn on the lamp on the nightstand located to the left of the bed") into what a grounder needs:
// the affordances the verb implies, the target object, the part and functional-element nouns,
// spatial qualifiers of the target (top/bottom/left/right/middle/ordinals) and spatial references
// to other objects ("next to the fridge", "between the window and the bed"). The vocabulary is a
// fixed lexicon (task_lexicon.cpp); nothing is learned, so the result is deterministic.

#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"

namespace fungraph::query {

// A noun phrase resolved against the lexicon.
struct NounRef {
  std::string concept_name;  // canonical concept, e.g. "dresser", "refrigerator", "socket"
  std::string phrase;        // the words as written, singular, e.g. "ceiling light"
  bool plural = false;
};

struct AffordanceWeight {
  Affordance affordance = Affordance::kRotate;
  double weight = 0;  // (0, 1]: how strongly the task implies this affordance
};

enum class Vertical { kNone, kTop, kBottom, kMiddle };
enum class Horizontal { kNone, kLeft, kRight, kMiddle };
// Direction an ordinal counts from ("second drawer from the bottom").
enum class OrdinalFrom { kDefault, kTop, kBottom, kLeft, kRight };

// Relation of the target to a referenced object.
enum class Relation {
  kNear,      // next to, beside, by, near, behind, in front of, from, at
  kAbove,     // above, over
  kBelow,     // below, under, beneath
  kOn,        // on, on top of (the target stands on the reference)
  kSupports,  // "with the TV on top" (the reference stands on the target)
  kBetween,   // between A and B (two nouns)
  kLeftOf,    // to the left of, on the left side of
  kRightOf,
};

struct SpatialReference {
  Relation relation = Relation::kNear;
  std::vector<NounRef> nouns;  // one, or two for kBetween
};

struct ParsedTask {
  std::string text;                           // the description as given
  std::string verb;                           // canonical verb ("open", "turn on"), "" if none
  std::vector<AffordanceWeight> affordances;  // sorted by weight, then class id; may be empty
  std::optional<NounRef> target;              // the object acted on (or the instrument, below)
  bool target_from_part = false;        // "Open the door": the part noun stands in for the object
  std::optional<NounRef> goal;          // "Turn on the TV using the remote": the TV
  std::optional<NounRef> part;          // drawer, door, lid
  std::optional<NounRef> element;       // handle, knob, switch, button, pedal, socket, dial
  std::vector<std::string> attributes;  // colour/material words: "white", "wooden"
  Vertical vertical = Vertical::kNone;
  Horizontal horizontal = Horizontal::kNone;
  int ordinal = 0;  // 1-based; -1 = last; 0 = none
  OrdinalFrom ordinal_from = OrdinalFrom::kDefault;
  std::vector<SpatialReference> references;
  bool want_all = false;  // "both", "all", "every" or a plural target without "one of"
  std::vector<std::string> unknown_words;  // content words the lexicon does not know

  // True when the parse found at least one expected affordance and an object or element noun.
  bool Complete() const;
  // One line for logs and explanations: "verb=open aff=hook_pull:1,... target=dresser ...".
  std::string Summary() const;
};

ParsedTask ParseTask(const std::string& text);

// Lowercase words of `text` with possessives ("stovetop's") and punctuation removed.
std::vector<std::string> Tokenize(const std::string& text);

std::string_view RelationName(Relation r);

// --- Label matching against graph labels (object classes, contextual element names) ---

// How well a graph label (e.g. "cabinet", "freezer handle", "wall_socket") names `noun`:
// 1.0 when the label contains the phrase as written, 0.85 for a synonym of the same concept,
// 0.6 for a broader or narrower concept (dresser vs cabinet, freezer vs refrigerator), else 0.
double LabelMatch(const NounRef& noun, const std::string& label);

// Canonical concept of a single word or phrase, "" if unknown (for tests and tools).
std::string ConceptOf(const std::string& phrase);

// Affordances a functional-element concept implies on its own ("knob" -> rotate, pinch_pull).
std::vector<AffordanceWeight> ElementAffordances(const std::string& element_concept);

}  // namespace fungraph::query
