// Starts every 3D view of the page; marks the page when all are drawn.
Promise.all((window.vsoptMachines || []).map(function (id) { window.vsoptMachine(id); return window.vsoptScenes[id].drawn; }))
  .then(function () { document.body.dataset.machine = "drawn"; });
