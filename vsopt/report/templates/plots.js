// Draws every <div class="plot"> from the JSON beside it; marks the page ready when all are drawn.
(function () {
  const pending = [];
  document.querySelectorAll("div.plot").forEach(function (div) {
    const fig = JSON.parse(document.getElementById(div.id + "-data").textContent);
    pending.push(Plotly.newPlot(div, fig.data, fig.layout, {responsive: true, displaylogo: false, showSendToCloud: false, showEditInChartStudio: false}));
  });
  window.vsoptPlots = Promise.all(pending).then(function () { document.body.dataset.plots = "drawn"; });
})();
