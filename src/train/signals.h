// SIGINT / SIGTERM handling for training: the first signal sets a flag the
// trainer polls after each step (it saves a checkpoint and exits cleanly);
// a second SIGINT falls back to the default action.
//
//   StopSignals::install();
//   if (StopSignals::requested()) { save(); return; }
#pragma once

namespace dtcl::train {

class StopSignals {
 public:
  /// Installs the handlers (idempotent).
  static void install();
  /// True once SIGINT or SIGTERM arrived.
  static bool requested();
  /// The signal number received (0 if none).
  static int signal_number();
  /// Clears the flag (tests).
  static void reset();
};

}  // namespace dtcl::train
