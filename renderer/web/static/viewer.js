// The page of `renderer serve`: the mouse, wheel and keys go to the server as
// jupyter_rfb-style events; the frames it renders come back and are drawn here.
// window.rendererView holds what the page has seen (tests and benchmarks read it).
(() => {
  "use strict";
  const canvas = document.getElementById("view");
  const context = canvas.getContext("2d");
  const status = document.getElementById("status");
  const help = document.getElementById("help");
  const token = new URLSearchParams(location.search).get("token") || "";
  const NAMED = new Set(["ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "Escape", "Home"]);
  const BUTTONS = {0: 1, 1: 3, 2: 2}; // DOM button -> 1 left, 2 right, 3 middle
  const view = window.rendererView = {seq: 0, frames: 0, header: null, latencies: [], open: false, error: null};
  const sentAt = new Map(); // seq -> performance.now() when sent
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws?token=${encodeURIComponent(token)}`);
  ws.binaryType = "arraybuffer";

  function send(event) {
    if (ws.readyState !== WebSocket.OPEN) return;
    event.seq = ++view.seq;
    sentAt.set(event.seq, performance.now());
    ws.send(JSON.stringify(event));
  }
  function position(ev) { // in frame pixels, from the top left
    const box = canvas.getBoundingClientRect();
    return {x: (ev.clientX - box.left) * canvas.width / box.width, y: (ev.clientY - box.top) * canvas.height / box.height};
  }
  function modifiers(ev) { return ["Shift", "Control", "Alt", "Meta"].filter(m => ev.getModifierState(m)); }

  canvas.addEventListener("pointerdown", ev => {
    canvas.focus();
    try { canvas.setPointerCapture(ev.pointerId); } catch (error) { /* not a live pointer (a script's event) */ }
    send({type: "pointer_down", ...position(ev), button: BUTTONS[ev.button] || 0, modifiers: modifiers(ev)});
    ev.preventDefault();
  });
  canvas.addEventListener("pointermove", ev => { if (ev.buttons) send({type: "pointer_move", ...position(ev)}); });
  canvas.addEventListener("pointerup", ev => {
    send({type: "pointer_up", ...position(ev), button: BUTTONS[ev.button] || 0, modifiers: modifiers(ev)});
  });
  canvas.addEventListener("contextmenu", ev => ev.preventDefault());
  canvas.addEventListener("wheel", ev => {
    ev.preventDefault();
    send({type: "wheel", dy: ev.deltaY * [1, 16, 600][ev.deltaMode], modifiers: modifiers(ev)});
  }, {passive: false});
  canvas.addEventListener("keydown", ev => {
    if (ev.ctrlKey || ev.altKey || ev.metaKey) return; // the browser's own shortcuts
    if (ev.key.length === 1 || NAMED.has(ev.key) || /^F\d\d?$/.test(ev.key)) {
      ev.preventDefault();
      send({type: "key_down", key: ev.key, modifiers: modifiers(ev)});
    }
  });

  let shown = Promise.resolve(); // frames are drawn in the order they came
  async function draw(data) {
    const length = new DataView(data).getUint32(0);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(data, 4, length)));
    const blob = new Blob([new Uint8Array(data, 4 + length)], {type: `image/${header.format}`});
    const bitmap = await createImageBitmap(blob, {colorSpaceConversion: "none", premultiplyAlpha: "none"});
    context.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
    bitmap.close();
    ws.send(JSON.stringify({type: "ack", frame: header.frame}));
    const now = performance.now();
    for (const [seq, time] of sentAt) {
      if (seq <= header.seq) { view.latencies.push(now - time); sentAt.delete(seq); }
    }
    view.frames += 1;
    view.header = header;
    const spp = header.spp ? ` ${header.spp} spp` : "";
    const state = header.still ? "still (PNG)" : header.spp ? "refining (JPEG)" : "moving (JPEG)";
    status.textContent = `${header.width}x${header.height}  ${header.method}${spp}  ${state}` +
      `  ${header.render_ms.toFixed(1)} ms  |  ${header.status}  |  h: keys`;
    if (header.save) {
      const link = Object.assign(document.createElement("a"), {href: URL.createObjectURL(blob), download: header.save});
      link.click();
      setTimeout(() => URL.revokeObjectURL(link.href), 1000);
    }
  }
  ws.onopen = () => { view.open = true; canvas.focus(); };
  ws.onmessage = message => {
    if (typeof message.data !== "string") {
      shown = shown.then(() => draw(message.data)).catch(error => { status.textContent = `cannot show a frame: ${error}`; });
      return;
    }
    const text = JSON.parse(message.data);
    if (text.help) { help.textContent = text.help; help.hidden = !help.hidden; }
    if (text.error) { view.error = text.error; status.textContent = `error: ${text.error}`; }
  };
  ws.onclose = event => {
    view.open = false;
    if (!view.error) status.textContent = `disconnected (${event.code}${event.reason ? ": " + event.reason : ""}); reload to reconnect`;
  };
})();
