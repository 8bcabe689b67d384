// Text from inputs (rotor names, job values) inside Markdown reports (report.md): it must read as
// the text it is, never as Markdown or HTML structure of the report.
#pragma once

#include <string>
#include <string_view>

namespace gyrosyn::synthesis {

/// `text` as one line of inline Markdown: line breaks and other control characters become
/// spaces, & < > become HTML entities (no tags or entities survive), and the characters with
/// inline Markdown meaning (\ ` * _ [ ] ( ) ! | ~ #) are backslash-escaped (CommonMark §2.4).
std::string MarkdownText(std::string_view text);

/// A fenced code block holding `text` verbatim: the fence is one backtick longer than the longest
/// backtick run in `text`, so the text cannot close it. `info` is the language ("json", "").
std::string MarkdownCodeBlock(std::string_view text, std::string_view info = "");

}  // namespace gyrosyn::synthesis
