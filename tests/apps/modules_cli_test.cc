// The modules loaded on first use (issue 15, item 8; libsysid/src/internal/module_loader.h):
// libflapkit_mat.so (MAT files, matio) and libflapkit_plot.so (plots, PLplot). The program links
// neither library; a copy of the program in a folder without the modules still runs every
// command that needs neither, and a command that needs one fails with the contract's one-line
// error (exit 2) naming the missing file and what to do, writing nothing. With the modules copied
// beside it, the same commands work.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {
namespace modules_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string Folder(const std::string& file) { return file.substr(0, file.rfind('/')); }

TEST(ModulesCliTest, WithoutItsModulesTheProgramNamesTheMissingFile) {
  TempDir dir;
  const std::string prog = dir.File("flapkit");
  ASSERT_EQ(Run("cp " + Quote(FlapkitBinary()) + " " + Quote(prog)).exit_code, 0);
  const std::string run = Quote(prog) + " ";
  const std::string csv = Quote(SourcePath("tests/data/mat/record.csv"));
  const std::string mat = Quote(SourcePath("tests/data/mat/record_v5.mat"));
  const std::string plant = Quote(SourcePath("data/reference/appendix_plant_4th_order.json"));

  // The program's own ldd: neither library is linked (the reason for the modules).
  const CommandResult ldd = Run("ldd " + Quote(prog));
  ASSERT_EQ(ldd.exit_code, 0) << Show(ldd);
  EXPECT_EQ(ldd.out.find("libmatio"), std::string::npos) << ldd.out;
  EXPECT_EQ(ldd.out.find("libplplot"), std::string::npos) << ldd.out;

  // Needing no module: runs.
  CommandResult r = Run(run + "identify " + csv + " --order 4 -o " + Quote(dir.File("m.json")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);

  // Reading a MAT record, writing a MAT model, drawing a plot: exit 2, one line, nothing written.
  r = Run(run + "identify " + mat + " --order 4 -o " + Quote(dir.File("a.json")));
  ExpectOneLineError(r, 2, "MAT files need the module libflapkit_mat.so, not found in ");
  EXPECT_NE(r.err.find("reinstall flapkit, or build the CMake target flapkit_mat"),
            std::string::npos)
      << r.err;
  r = Run(run + "identify " + csv + " --order 4 -o " + Quote(dir.File("m.mat")));
  ExpectOneLineError(r, 2, "cannot write " + dir.File("m.mat") + ": MAT files need the module");
  r = Run(run + "bode " + plant + " --plot " + Quote(dir.File("p.svg")));
  ExpectOneLineError(r, 2, "plots need the module libflapkit_plot.so, not found in " + dir.path());
  EXPECT_NE(r.err.find("build the CMake target flapkit_plot"), std::string::npos) << r.err;
  EXPECT_EQ(ListFolder(dir.path()), (std::vector<std::string>{"flapkit", "m.json"}));

  // The modules beside the program (the build's layout): the same commands work.
  const std::string built = Folder(FlapkitBinary());
  ASSERT_EQ(Run("cp " + Quote(built + "/libflapkit_mat.so") + " " +
                Quote(built + "/libflapkit_plot.so") + " " + Quote(dir.path()))
                .exit_code,
            0);
  r = Run(run + "identify " + mat + " --order 4 -o " + Quote(dir.File("m.mat")));
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  r = Run(run + "bode " + plant + " --plot " + Quote(dir.File("p.svg")));
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(ReadBytes(dir.File("p.svg")).find("<svg"), std::string::npos);
}

}  // namespace
}  // namespace modules_cli_test
}  // namespace flapkit_test
