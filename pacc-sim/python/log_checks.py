"""What the two log checkers share: decoding Foxglove's protobuf schemas and the exit protocol
(run a check, print its lines, then one verdict)."""

import sys


def report(tool, subject, check, unreadable):
    """Runs `check()` (returning failures and lines), prints the lines and `TOOL: SUBJECT: OK`
    or one `FAIL` line a failure on stderr; an exception raised by the check is one failure,
    worded by `unreadable(error)`. Returns the process's exit code."""
    try:
        failures, lines = check()
    except Exception as error:  # noqa: BLE001 - any connection, read or decoding error fails
        failures, lines = [unreadable(error)], []
    for line in lines:
        print(line)
    if failures:
        for failure in failures:
            print(f"{tool}: {subject}: FAIL: {failure}", file=sys.stderr)
        return 1
    print(f"{tool}: {subject}: OK")
    return 0


def protobuf_class(schema_name, descriptor_set):
    """The message class `schema_name` built from a serialised FileDescriptorSet (bytes), its
    files added once their dependencies are."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    files = list(descriptor_pb2.FileDescriptorSet.FromString(descriptor_set).file)
    pool = descriptor_pool.DescriptorPool()
    added = set()
    while files:
        ready = [f for f in files if all(d in added for d in f.dependency)]
        if not ready:
            raise ValueError(f"schema {schema_name}: unresolved dependencies")
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            files.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
