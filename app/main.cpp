// slidelink: a flexible beam sliding through a moving prismatic hub.
#include "app/commands.hpp"
#include "core/atomic_file.hpp"

int main(int argc, char** argv) {
  slidelink::remove_temporaries_on_signal();
  return slidelink::app::run_cli(argc, argv);
}
