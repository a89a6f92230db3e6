"""OWL reasoning through owlready2: HermiT or Pellet, for consistency and classification.

Both reasoners are Java programs shipped with owlready2. owlready2 0.50 and 0.51 ship a
Pellet built for Java 25; HermiT runs on Java 17. A usable Java is looked for in JAVA_HOME,
then on PATH, then among the JDKs installed in the system's JVM folder (newest first).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import owlready2

from wba_rules.errors import KnowledgeBaseError

__all__ = ["REASONERS", "JavaRuntime", "find_java", "ReasoningReport", "reason"]

REASONERS = {"hermit": 17, "pellet": 25}  # reasoner -> the oldest Java major version it runs on
JVM_FOLDERS = (Path("/usr/lib/jvm"), Path("/usr/java"), Path("/opt/java"))


@dataclass(frozen=True)
class JavaRuntime:
    executable: str
    major: int
    found_in: str  # "JAVA_HOME", "PATH" or the JVM folder


def _major_version(java: str) -> int | None:
    try:
        output = subprocess.run([java, "-version"], capture_output=True, text=True, timeout=30).stderr
    except (OSError, subprocess.TimeoutExpired):
        return None
    match = re.search(r'version "(\d+)(?:\.(\d+))?', output)
    if not match:
        return None
    major = int(match.group(1))
    return int(match.group(2)) if major == 1 and match.group(2) else major  # "1.8" is Java 8


def _candidates() -> list[tuple[str, str]]:
    found: list[tuple[str, str]] = []
    home = os.environ.get("JAVA_HOME")
    if home:
        found.append((str(Path(home) / "bin" / "java"), "JAVA_HOME"))
    on_path = shutil.which("java")
    if on_path:
        found.append((on_path, "PATH"))
    for folder in JVM_FOLDERS:
        if folder.is_dir():
            for jdk in sorted(folder.iterdir()):
                java = jdk / "bin" / "java"
                if java.is_file():
                    found.append((str(java), str(folder)))
    return found


def find_java(minimum_major: int) -> JavaRuntime:
    """The first Java of at least ``minimum_major`` in JAVA_HOME, PATH, then the newest installed.

    Raises KnowledgeBaseError naming the versions found and the version needed.
    """
    seen: list[str] = []
    best: JavaRuntime | None = None
    for executable, where in _candidates():
        major = _major_version(executable)
        if major is None:
            continue
        seen.append(f"Java {major} ({where}: {executable})")
        runtime = JavaRuntime(executable, major, where)
        if major >= minimum_major and where in ("JAVA_HOME", "PATH"):
            return runtime  # the user's choice wins when it is new enough
        if major >= minimum_major and (best is None or major > best.major):
            best = runtime
    if best is not None:
        return best
    found = "; ".join(seen) if seen else "no Java at all"
    raise KnowledgeBaseError(f"needs Java {minimum_major} or newer, found {found}. Install a JDK "
                             f"{minimum_major}+ (e.g. Temurin) or set JAVA_HOME", source="reason")


@dataclass(frozen=True)
class ReasoningReport:
    reasoner: str
    java: JavaRuntime
    consistent: bool
    inconsistent_classes: tuple[str, ...]
    detail: str = ""


def reason(world: owlready2.World, reasoner: str = "hermit") -> ReasoningReport:
    """Check consistency and classify; the inferred class memberships are kept in the world."""
    if reasoner not in REASONERS:
        raise KnowledgeBaseError(f"unknown reasoner {reasoner!r}: expected one of {', '.join(REASONERS)}",
                                 source="reason")
    java = find_java(REASONERS[reasoner])
    owlready2.JAVA_EXE = java.executable
    run = owlready2.sync_reasoner_hermit if reasoner == "hermit" else owlready2.sync_reasoner_pellet
    try:
        run(world, debug=0)
    except owlready2.OwlReadyInconsistentOntologyError as exc:
        lines = str(exc).strip().splitlines()  # the verdict is the last line: Pellet logs warnings before it
        return ReasoningReport(reasoner, java, False, (), lines[-1] if lines else "")
    except (owlready2.OwlReadyJavaError, subprocess.CalledProcessError, OSError) as exc:
        raise KnowledgeBaseError(f"{reasoner} failed: {str(exc).strip().splitlines()[-1][:300]}",
                                 source="reason") from None
    unsatisfiable = tuple(sorted(c.iri for c in world.inconsistent_classes()))
    return ReasoningReport(reasoner, java, not unsatisfiable, unsatisfiable)
