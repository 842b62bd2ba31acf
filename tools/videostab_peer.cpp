// OpenCV videostab's stabilizers at their defaults, as a peer for the
// benchmark: reads a clip, writes the stabilized clip (FFV1).
//
//   stableflow-videostab-peer one-pass|two-pass IN OUT.avi
#include <cstdio>
#include <cstring>

#include <opencv2/videoio.hpp>
#include <opencv2/videostab.hpp>

using namespace cv::videostab;

int main(int argc, char** argv) {
  if (argc != 4 || (std::strcmp(argv[1], "one-pass") != 0 &&
                    std::strcmp(argv[1], "two-pass") != 0)) {
    std::fprintf(stderr, "usage: %s one-pass|two-pass IN OUT.avi\n", argv[0]);
    return 2;
  }
  cv::Ptr<VideoFileSource> source = cv::makePtr<VideoFileSource>(argv[2]);
  const double fps = source->fps() > 0 ? source->fps() : 30.0;
  cv::Ptr<StabilizerBase> stabilizer;
  cv::Ptr<IFrameSource> frames;
  if (std::strcmp(argv[1], "one-pass") == 0) {
    auto one = cv::makePtr<OnePassStabilizer>();
    one->setFrameSource(source);
    stabilizer = one;
    frames = one;
  } else {
    auto two = cv::makePtr<TwoPassStabilizer>();
    two->setFrameSource(source);
    stabilizer = two;
    frames = two;
  }
  stabilizer->setLog(cv::makePtr<NullLog>());
  cv::VideoWriter writer;
  for (cv::Mat frame = frames->nextFrame(); !frame.empty();
       frame = frames->nextFrame()) {
    if (!writer.isOpened() &&
        !writer.open(argv[3], cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps,
                     frame.size(), true)) {
      std::fprintf(stderr, "cannot write %s\n", argv[3]);
      return 1;
    }
    writer.write(frame);
  }
  return 0;
}
