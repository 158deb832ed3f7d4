// Independent check of an MCAP file with Foxglove's TypeScript reader (@mcap/core).
// Usage: node read_mcap.mjs FILE  -> prints one JSON object: topics with counts, attachments, metadata.
// Exit 1 with a message when the file is not valid MCAP (magic, footer, summary or chunk CRCs).
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

const file = process.argv[2];
const handle = await open(file, "r");
try {
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers: await loadDecompressHandlers(),
  });
  const topics = {};
  for (const ch of reader.channelsById.values()) {
    topics[ch.topic] = { schema: reader.schemasById.get(ch.schemaId)?.name ?? "", encoding: ch.messageEncoding, count: 0 };
  }
  let firstJson = null;
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(msg.channelId);
    topics[ch.topic].count += 1;
    if (ch.topic === "/dpfdi/episodes" && firstJson === null) {
      firstJson = JSON.parse(new TextDecoder().decode(msg.data));
    }
  }
  const attachments = {};
  for await (const a of reader.readAttachments({ validateCrcs: true })) {
    attachments[a.name] = { mediaType: a.mediaType, bytes: a.data.byteLength };
  }
  const metadata = {};
  for await (const m of reader.readMetadata()) {
    metadata[m.name] = Object.fromEntries(m.metadata);
  }
  const stats = reader.statistics;
  console.log(JSON.stringify({
    topics, attachments, metadata, firstEpisodeLog: firstJson,
    chunks: reader.chunkIndexes.length,
    compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
    messageCount: stats ? Number(stats.messageCount) : null,
  }));
} catch (err) {
  console.error(`${file}: ${err.message}`);
  process.exitCode = 1;
} finally {
  await handle.close();
}
