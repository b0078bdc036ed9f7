"""The kept fuzz corpora of orchard_drivers still pass their targets (scripts/fuzz --check).

Every file in src/orchard_drivers/fuzz/corpus/<target>/ is run once through its libFuzzer
target (built with clang++ and ASan/UBSan by scripts/fuzz, cached by timestamps), so a change
of a decoder that crashes, leaks, or breaks an oracle on an input the fuzzer once found fails
here, without spending fuzzing time in scripts/test.
"""
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
CORPUS = os.path.join(ROOT, 'src', 'orchard_drivers', 'fuzz', 'corpus')
TARGETS = ('fuzz_lms200', 'fuzz_nmea', 'fuzz_lms200_emulator')


def test_every_target_has_a_small_kept_corpus():
    total = 0
    for target in TARGETS:
        files = os.listdir(os.path.join(CORPUS, target))
        assert files, target + ': empty corpus'
        total += sum(os.path.getsize(os.path.join(CORPUS, target, f)) for f in files)
    # Kept small (minimised with -merge=1); the repository is not a fuzzing archive.
    assert total < 1024 * 1024, total


def test_fuzz_check_passes_on_the_kept_corpus():
    out = subprocess.run([os.path.join(ROOT, 'scripts', 'fuzz'), '--check'], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    for target in TARGETS:
        assert 'fuzz: %s: ' % target in out.stdout and 'corpus files pass' in out.stdout, \
            out.stdout


def test_fuzz_rejects_an_unknown_target():
    out = subprocess.run([os.path.join(ROOT, 'scripts', 'fuzz'), '--check', '--target', 'nope'],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "'nope'" in out.stderr, out.stderr
