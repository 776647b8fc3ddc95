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

namespace gist::metrics {

struct StyleRewrite {
  std::string style;  // "hand_written", "step_list"
  std::string text;
  int sentences = 0;  // of the input
  int rewritten = 0;  // of those, rewritten by a rule
};

std::vector<StyleRewrite> RewriteGistStyles(const std::string& gist_text);

}  // namespace gist::metrics
