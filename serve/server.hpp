#pragma once
// slidelink serve: the HTTP side. Every request needs the token (128 random
// bits, printed once in the URL, then kept in a cookie); the routes are
// fixed and nothing a browser sends names a file.

#include <string>

#include "app/serve_args.hpp"

namespace slidelink::serve {

// Runs the server until SIGINT, SIGTERM or SIGHUP; the exit status.
int serve_main(const app::ServeArgs& a);

// 32 hex digits from the kernel's random source; throws std::runtime_error.
std::string make_token();

// a == b in time that does not depend on where they differ.
bool same_token(const std::string& a, const std::string& b);

// The value of cookie `name` in a Cookie header, or "".
std::string cookie_value(const std::string& header, const std::string& name);

}  // namespace slidelink::serve
