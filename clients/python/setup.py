"""The API's modules (tessera.v1.*_pb2 and *_pb2_grpc) are generated from the
checkout's api/ folder when the package is built, by protoc and
grpc_python_plugin, into the build beside tessera_client; they are never kept
in the source tree."""
import glob
import os
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

API = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "api"))


class BuildWithApi(build_py):
    def run(self):
        super().run()
        protoc, plugin = shutil.which("protoc"), shutil.which("grpc_python_plugin")
        if not protoc or not plugin:
            raise SystemExit("tessera-client: building needs protoc and grpc_python_plugin "
                             "(Debian: protobuf-compiler protobuf-compiler-grpc)")
        protos = sorted(glob.glob(os.path.join(API, "tessera", "v1", "*.proto")))
        if not protos:
            raise SystemExit(f"tessera-client: no tessera/v1/*.proto under {API}: build it "
                             "from a Tessera checkout (clients/python)")
        subprocess.run([protoc, f"-I{API}", f"--python_out={self.build_lib}",
                        f"--grpc_out={self.build_lib}", f"--plugin=protoc-gen-grpc={plugin}",
                        *protos], check=True)


setup(cmdclass={"build_py": BuildWithApi})
