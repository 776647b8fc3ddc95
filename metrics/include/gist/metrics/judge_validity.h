// The research note's V5 check (instruction-evaluation.md §6, "no template
// preference"): the judge must not reward GIST's wording. RewriteGistStyles
// turns an instruction in the GIST template's sentence forms into the same
// content (every turn, distance, landmark with its side, the end with the
// target's side and section) in two other styles, by fixed rules:
//
//   hand_written  a person's plain prose: "Go forward about ten metres.
//                 You'll pass the Pickles on your left. Make a right. ...
//                 Stop when the X is on your left, in the Y section."
//   step_list     a numbered list of actions in NavComposer's manner, but
//                 with the permanent landmarks and distances: "1. Move
//                 ahead roughly 10 m, the Pickles to your left. 2. Take a
//                 right. ... 5. Stop; you will find the X to your left."
//
//   for (const StyleRewrite& r : RewriteGistStyles(gist_text)) Judge(...);
//
// The acceptance (note §6): each criterion of a rewrite within 0.5 of
// GIST's, on average over routes. Sentences not in the template's forms are
// kept as they are (the rewrite is then partial; `rewritten` counts the
// sentences changed).
#pragma once

#include <string>
#include <vector>

#include "gist/metrics/instruction_judge.h"

namespace gist::metrics {

struct StyleRewrite {
  std::string style;  // "hand_written", "step_list"
  std::string text;
  int sentences = 0;  // of the input
  int rewritten = 0;  // of those, rewritten by a rule
};

std::vector<StyleRewrite> RewriteGistStyles(const std::string& gist_text);

// The research note's V1 (targeted sensitivity) and V4 (must-fail) texts for
// one ground-truth route. The reference is written from the route itself in
// a plain style that is not GIST's: "Go forward 3 meters, you'll pass the
// Pickles on your left. Make a right. ... Stop: the X will be on your
// right." (every turn, each segment's length to the metre, one category
// placed within 2 m of the segment's middle with its side, when there is
// one, named by the judge vocabulary's first phrase; the end with the
// target's side). Its one-fault edits each name the criterion they must
// lower by ≥ 1 (note §6, V1; the coupled pairs EC+SC and LU+UD count
// either); the must-fail texts must score ≤ 2.0 overall (V4).
struct ValidityCase {
  std::string name;     // "flip_turn", "word_salad", ...
  std::string targets;  // V1: "safety", "ego|safety"; V4: ""
  std::string text;
};
struct ValiditySet {
  std::string reference;
  std::vector<ValidityCase> v1;  // empty when the edit does not apply
  std::vector<ValidityCase> v4;
};
// `other_route_text` is another route's reference (V4's shuffled negative).
ValiditySet MakeValiditySet(const TruthRoute& route,
                            const TruthStore& truth,
                            const JudgeConfig& config,
                            const std::string& target,
                            const std::string& other_route_text);

}  // namespace gist::metrics
