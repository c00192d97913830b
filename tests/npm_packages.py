"""npm packages the tests run (three.js builds, the Khronos glTF validator), fetched once.

``npm pack`` downloads a release's tarball from the registry into pytest's
cache folder, where it is unpacked and kept between runs; nothing from npm
is committed.  Tests skip, with the reason, where npm or the registry is
missing.
"""

from __future__ import annotations

import shutil
import subprocess
import tarfile
from pathlib import Path

import pytest

GLTF_VALIDATOR = "2.0.0-dev.3.10"


def npm_package(cache, name: str, version: str) -> Path:
    """The unpacked ``package/`` folder of ``name@version``, cached between runs."""
    folder = Path(cache.mkdir(f"npm-{name}-{version}"))
    done_mark = folder / ".unpacked"
    if done_mark.exists():
        return folder / "package"
    npm = shutil.which("npm")
    if npm is None:
        pytest.skip(f"npm is not installed; it fetches {name}@{version} for this test")
    done = subprocess.run([npm, "pack", f"{name}@{version}", "--pack-destination", str(folder),
                           "--silent"], capture_output=True, text=True, timeout=600)
    tgz = next(folder.glob("*.tgz"), None)
    if done.returncode != 0 or tgz is None:
        pytest.skip(f"npm could not fetch {name}@{version}: {done.stderr.strip()[:200]}")
    shutil.rmtree(folder / "package", ignore_errors=True)
    with tarfile.open(tgz) as tar:
        if hasattr(tarfile, "data_filter"):
            tar.extractall(folder, filter="data")
        else:  # Python before 3.10.12 / 3.11.4
            tar.extractall(folder)
    tgz.unlink()
    done_mark.write_text("ok")
    return folder / "package"


VALIDATE_JS = r"""
const fs = require("fs");
const validator = require(process.argv[2]);
(async () => {
  const out = {};
  for (const f of process.argv.slice(3)) {
    out[f] = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)),
                                           {maxIssues: 0, writeTimestamp: false});
  }
  process.stdout.write(JSON.stringify(out));
})().catch((e) => { console.error(String(e)); process.exit(1); });
"""


def validate_gltf(cache, paths: list[Path]) -> dict[str, dict]:
    """The Khronos glTF validator's report of each file (``issues``: counts and messages)."""
    import json

    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed; it runs the glTF validator (apt-get install npm)")
    package = npm_package(cache, "gltf-validator", GLTF_VALIDATOR)
    script = package.parent / "validate.js"
    script.write_text(VALIDATE_JS)
    done = subprocess.run([node, str(script), str(package / "index.js"),
                           *[str(p) for p in paths]],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)
