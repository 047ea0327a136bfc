#pragma once
// The page slidelink serve sends: a view that shows the frames and sends
// the mouse and keys back, and a line of downloads. No other file is served.

namespace slidelink::serve {

extern const char* const kPageHtml;

}  // namespace slidelink::serve
