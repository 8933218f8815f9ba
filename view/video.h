// Replay -> video: picks the recorded state for each output frame, renders it with the
// replay's own table description, and writes a GIF, numbered PNG frames or an MP4.
#pragma once

#include <string>

#include "view/render.h"
#include "view/replay.h"

namespace foos {

struct VideoOptions {
  std::string out;  // FILE.gif, FILE.mp4, or a folder (ends with '/' or exists as one)
  RenderOptions render;
  double fps = 30;      // output frames per second of simulated time
  int track = -1;       // -1: every track, one after another
  long max_frames = 0;  // 0: no limit
};

struct VideoStats {
  long frames = 0;
  double render_s = 0;  // time spent ray tracing (rendering only, no encoding)
  double total_s = 0;
  std::string written;  // the path written (file or folder)
};

// Output frame k shows the simulated moment k / fps of the chosen tracks played back to
// back: the recorded entry at step floor(k * control_hz / fps) (terminal states shown as
// their own entry). Events of the entries skipped between two frames are shown too, and a
// terminal event stays on screen for half a second.
VideoStats render_replay_video(const Replay& replay, const VideoOptions& opt);

}  // namespace foos
